"""The KD-tree lookups of troop.core.sensing (from INDEX_FROM obstacles on) against the dense
(m, n) lookups: the same M_l (eq. 13), the same (vehicle, obstacle) pairs in the same order and
the same obstacle cost vectors, bit for bit, over random positions, centres, widths and cutoffs
(hypothesis). Some centres sit on a vehicle's reach, where rounding decides."""

from __future__ import annotations

from contextlib import AbstractContextManager
from unittest import mock

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from troop.config.schema import ObstacleCombine
from troop.core import sensing
from troop.core.planners.contour import obstacle_cost
from troop.core.sensing import KnownObstacles, in_range

PROFILE = settings(
    max_examples=80,
    deadline=None,
    derandomize=True,  # the same examples on every machine, no example database
    database=None,
)
RADIUS = 0.7  # the contour radius r


def indexed() -> AbstractContextManager[object]:
    """Lookups through the KD-trees at any number of obstacles."""
    return mock.patch.object(sensing, "INDEX_FROM", 0)


def dense() -> AbstractContextManager[object]:
    """Lookups over all (m, n) pairs at any number of obstacles."""
    return mock.patch.object(sensing, "INDEX_FROM", 2**62)


World = tuple[np.ndarray, np.ndarray, float, np.ndarray]


@st.composite
def worlds(draw: st.DrawFn) -> World:
    """(m, D) positions, (n, D) centres, a reach and (n,) rim: some centres sit `reach` from
    vehicle rim[j] (as near as rounding allows; -1 for the others)."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    dims = draw(st.integers(1, 3))
    half = draw(st.sampled_from([1.0, 30.0, 1e6]))
    m, n = draw(st.integers(1, 40)), draw(st.integers(1, 90))
    reach = half * draw(st.sampled_from([1e-3, 0.05, 0.3, 3.0]))
    positions = rng.uniform(-half, half, (m, dims))
    centres = rng.uniform(-half, half, (n, dims))
    rim = rng.random(n) < draw(st.sampled_from([0.0, 0.3, 1.0]))
    heading = rng.normal(size=(n, dims))
    heading /= np.linalg.norm(heading, axis=1, keepdims=True)
    owner = rng.integers(0, m, n)
    centres[rim] = positions[owner[rim]] + reach * heading[rim]
    return positions, centres, reach, np.where(rim, owner, -1)


@PROFILE
@given(worlds())
def test_in_range_is_the_same_through_the_index(world: World) -> None:
    positions, centres, reach, _ = world
    with indexed():
        through_index = in_range(positions, centres, reach)
    with dense():
        over_all_pairs = in_range(positions, centres, reach)
    assert through_index.dtype == over_all_pairs.dtype == bool
    np.testing.assert_array_equal(through_index, over_all_pairs)


@PROFILE
@given(
    worlds(),
    st.integers(0, 2**32 - 1),
    st.sampled_from([0.5, 1.0, 4.0]),
    st.booleans(),
    st.booleans(),
    st.sampled_from(list(ObstacleCombine)),
)
def test_obstacle_pairs_and_costs_are_the_same_through_the_index(
    world: World,
    seed: int,
    cutoff: float,
    per_vehicle_widths: bool,
    partly_known: bool,
    combine: ObstacleCombine,
) -> None:
    """The rim's obstacles get the width that puts them on the cutoff's reach r + cutoff v, the
    widest (so theirs is the farthest reach the KD-trees are asked for)."""
    positions, centres, reach, rim = world
    rng = np.random.default_rng(seed)
    m, n = len(positions), len(centres)
    on_rim = rim >= 0
    rim_width = reach * (1 - RADIUS) / cutoff
    if per_vehicle_widths:
        widths = rim_width * rng.uniform(0.05, 1.0, (m, n))
        widths[rim[on_rim], on_rim] = rim_width
    else:
        widths = rim_width * rng.uniform(0.05, 1.0, n)
        widths[on_rim] = rim_width
    known = rng.random((m, n)) < 0.7 if partly_known else None
    obstacles = KnownObstacles(known, centres, widths, rng.uniform(1.0, 8.0, n))
    directions = rng.normal(size=(12, positions.shape[1]))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    found = {}
    for path, lookup in (("index", indexed), ("dense", dense)):
        with lookup():
            pairs = obstacles.within(positions, RADIUS * reach, cutoff)
            costs = obstacle_cost(
                positions, directions, RADIUS * reach, obstacles, combine, cutoff, 1.5
            )
        found[path] = pairs, costs
    (index_owner, index_peak), index_costs = found["index"]
    (dense_owner, dense_peak), dense_costs = found["dense"]
    np.testing.assert_array_equal(index_owner, dense_owner)
    np.testing.assert_array_equal(index_peak, dense_peak)
    np.testing.assert_array_equal(index_costs, dense_costs)
