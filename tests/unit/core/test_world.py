"""troop.core.world: eq. (12) obstacle map (sum and max), grid, workspace, core distances."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import ArrayLike

from troop.config.schema import ObstacleCombine
from troop.core.peaks import peaks_on_contour
from troop.core.world import Obstacles, Workspace, World, core_distances, map_grid, obstacle_map


def obstacles(centres: ArrayLike, weights: ArrayLike, widths: ArrayLike) -> Obstacles:
    return Obstacles(
        np.asarray(centres, dtype=float).reshape(-1, 2),
        np.asarray(weights, dtype=float),
        np.asarray(widths, dtype=float),
    )


def reference_map(
    point: Sequence[float],
    centres: Sequence[Sequence[float]],
    weights: Sequence[float],
    widths: Sequence[float],
    combine: str,
) -> float:
    """eq. (12) (sum) or Passino's largest peak (max), with plain math."""
    peaks = [
        c * math.exp(-((point[0] - cx) ** 2 + (point[1] - cy) ** 2) / v**2)
        for (cx, cy), c, v in zip(centres, weights, widths, strict=True)
    ]
    return sum(peaks) if combine == "sum" else max(peaks)


# --- obstacle_map --------------------------------------------------------------------------


@settings(max_examples=150, deadline=None)
@given(
    st.integers(1, 40),
    st.integers(1, 9),
    st.sampled_from(list(ObstacleCombine)),
    st.floats(0.1, 60.0),
    st.integers(0, 2**32 - 1),
)
def test_the_map_is_the_peaks_on_a_contour_of_radius_0_bit_for_bit(
    points: int, n: int, combine: ObstacleCombine, spread: float, seed: int
) -> None:
    """obstacle_map skips peaks_on_contour's matmul: the same bits as its general path (spread
    60: points so far from narrow peaks that their exponents reach the floor)."""
    rng = np.random.default_rng(seed)
    at = rng.uniform(-spread, spread, (points, 2))
    field = obstacles(rng.uniform(-5, 5, (n, 2)), rng.uniform(0.1, 5, n), rng.uniform(0.2, 3, n))
    owner = np.repeat(np.arange(points), n)
    expected = peaks_on_contour(
        at,
        np.eye(1, 2),
        0.0,
        owner,
        np.tile(field.centres, (points, 1)),
        np.tile(field.widths, points),
        np.tile(field.weights, points),
        combine,
    )[:, 0]
    assert obstacle_map(at, field, combine).tobytes() == expected.tobytes()


@pytest.mark.parametrize("combine", list(ObstacleCombine))
@pytest.mark.parametrize("point", [(1.0, 0.0), (0.0, -1.0), (0.6, 0.8), (-0.8, 0.6)])
def test_single_peak_at_distance_one(combine, point):
    # c = 2, v = 1, ||x - x_s|| = 1: M_p = 2 exp(-1) whatever the combination
    world = obstacles([[0.0, 0.0]], [2.0], [1.0])
    value = obstacle_map(np.array([point]), world, combine)
    assert value.shape == (1,)
    assert value[0] == pytest.approx(2.0 * math.exp(-1.0), rel=1e-12)


@pytest.mark.parametrize("combine", list(ObstacleCombine))
def test_single_peak_at_its_centre_is_its_weight(combine):
    world = obstacles([[3.0, -2.0]], [5.5], [0.7])
    assert obstacle_map(np.array([[3.0, -2.0]]), world, combine)[0] == pytest.approx(5.5)


def test_two_peaks_sum_and_max_by_hand():
    # peaks: c=2, v=1 at (0,0) and c=3, v=2 at (3,0)
    world = obstacles([[0.0, 0.0], [3.0, 0.0]], [2.0, 3.0], [1.0, 2.0])
    points = np.array([[1.0, 0.0], [0.0, 0.0], [3.0, 0.0], [1.5, 2.0]])
    e = math.exp
    # (1,0): d1 = 1, d2 = 2 -> 2 e^-1 and 3 e^(-4/4) = 3 e^-1
    # (0,0): d1 = 0, d2 = 3 -> 2 and 3 e^(-9/4)
    # (3,0): d1 = 3, d2 = 0 -> 2 e^-9 and 3
    # (1.5,2): d1^2 = d2^2 = 6.25 -> 2 e^-6.25 and 3 e^(-6.25/4)
    sums = [5 * e(-1), 2 + 3 * e(-2.25), 2 * e(-9) + 3, 2 * e(-6.25) + 3 * e(-1.5625)]
    maxes = [3 * e(-1), 2.0, 3.0, 3 * e(-1.5625)]
    got_sum = obstacle_map(points, world, ObstacleCombine.sum)
    got_max = obstacle_map(points, world, ObstacleCombine.max)
    assert got_sum.tolist() == pytest.approx(sums, rel=1e-12)
    assert got_max.tolist() == pytest.approx(maxes, rel=1e-12)


def test_max_picks_the_largest_weighted_peak_not_the_nearest_centre():
    # nearest centre (0,0) has c=1; a heavy peak c=10 at distance 1.5 dominates
    world = obstacles([[0.0, 0.0], [1.5, 0.0]], [1.0, 10.0], [1.0, 1.0])
    got = obstacle_map(np.array([[0.0, 0.0]]), world, ObstacleCombine.max)[0]
    assert got == pytest.approx(10.0 * math.exp(-2.25), rel=1e-12)


@pytest.mark.parametrize("combine", ["sum", "max"])
def test_random_points_match_plain_math(combine):
    rng = np.random.default_rng(7)
    centres = rng.uniform(95.0, 105.0, size=(6, 2))  # away from the origin on purpose
    weights = rng.uniform(0.5, 8.0, size=6)
    widths = rng.uniform(0.3, 2.5, size=6)
    points = rng.uniform(94.0, 106.0, size=(40, 2))
    world = obstacles(centres, weights, widths)
    got = obstacle_map(points, world, ObstacleCombine(combine))
    expected = [
        reference_map(p, centres.tolist(), weights.tolist(), widths.tolist(), combine)
        for p in points.tolist()
    ]
    assert got.tolist() == pytest.approx(expected, rel=1e-9, abs=1e-300)


@pytest.mark.parametrize("combine", list(ObstacleCombine))
def test_keeps_the_leading_shape_of_the_points(combine):
    world = obstacles([[0.0, 0.0]], [1.0], [1.0])
    points = np.zeros((2, 3, 2))
    points[1, 2] = [0.0, 2.0]
    got = obstacle_map(points, world, combine)
    assert got.shape == (2, 3)
    assert got[0, 0] == pytest.approx(1.0)
    assert got[1, 2] == pytest.approx(math.exp(-4.0), rel=1e-12)


@pytest.mark.parametrize("combine", list(ObstacleCombine))
def test_no_obstacles_gives_zeros(combine):
    world = obstacles(np.zeros((0, 2)), [], [])
    points = np.array([[[0.0, 0.0], [1.0, 2.0], [-3.0, 4.0]]])  # (1, 3, 2)
    got = obstacle_map(points, world, combine)
    assert got.shape == (1, 3)
    assert np.all(got == 0.0)


# --- map_grid --------------------------------------------------------------------------------


def test_map_grid_cell_centres_and_size():
    ws = Workspace(np.array([-1.0, 2.0]), np.array([3.0, 4.0]))
    grid, size = map_grid(ws, 4)
    # cell size (4/4, 2/4) = (1, 0.5); centres half a cell in from the lower corner
    assert size.tolist() == pytest.approx([1.0, 0.5])
    assert grid.shape == (4, 4, 2)
    xs = [-0.5, 0.5, 1.5, 2.5]
    ys = [2.25, 2.75, 3.25, 3.75]
    for row in range(4):
        for col in range(4):
            assert grid[row, col].tolist() == pytest.approx([xs[col], ys[row]])


def test_map_grid_single_cell_is_the_workspace_centre():
    ws = Workspace(np.array([0.0, 0.0]), np.array([30.0, 10.0]))
    grid, size = map_grid(ws, 1)
    assert grid.shape == (1, 1, 2)
    assert grid[0, 0].tolist() == pytest.approx([15.0, 5.0])
    assert size.tolist() == pytest.approx([30.0, 10.0])


# --- Workspace -----------------------------------------------------------------------------


def test_clamp_clips_each_coordinate_into_the_box():
    ws = Workspace(np.array([0.0, -5.0]), np.array([10.0, 5.0]))
    points = np.array([[-1.0, 0.0], [0.5, 0.5], [20.0, -7.0], [3.0, 9.0], [10.0, -5.0]])
    expected = [[0.0, 0.0], [0.5, 0.5], [10.0, -5.0], [3.0, 5.0], [10.0, -5.0]]
    assert ws.clamp(points).tolist() == expected
    # (..., 2) shapes work too
    assert ws.clamp(points.reshape(5, 1, 2)).reshape(5, 2).tolist() == expected


def test_contains_includes_the_bounds():
    ws = Workspace(np.array([0.0, -5.0]), np.array([10.0, 5.0]))
    points = np.array(
        [
            [0.0, -5.0],  # lower corner
            [10.0, 5.0],  # upper corner
            [5.0, 0.0],
            [-1e-9, 0.0],
            [5.0, 5.0 + 1e-9],
            [11.0, -6.0],
        ]
    )
    assert ws.contains(points).tolist() == [True, True, True, False, False, False]
    assert ws.contains(points.reshape(2, 3, 2)).shape == (2, 3)


# --- core_distances ------------------------------------------------------------------------


def test_core_distances_in_units_of_width():
    world = obstacles([[0.0, 0.0], [3.0, 4.0]], [1.0, 1.0], [2.0, 0.5])
    points = np.array([[3.0, 0.0], [0.0, 0.0], [3.0, 4.0]])
    got = core_distances(points, world)
    assert got.shape == (3, 2)
    # (3,0): 3/2 and 4/0.5; (0,0): 0 and 5/0.5; (3,4): 5/2 and 0
    np.testing.assert_allclose(got, [[1.5, 8.0], [0.0, 10.0], [2.5, 0.0]], rtol=1e-12)


# --- World -----------------------------------------------------------------------------------


def test_a_static_world_faces_the_same_obstacles_at_every_step():
    held = obstacles([[1.0, 2.0], [-3.0, 0.5]], [2.0, 4.0], [1.0, 0.5])
    world = World(Workspace(np.array([-5.0, -5.0]), np.array([5.0, 5.0])), held)
    for k in (0, 1, 17, 10_000):
        assert world.obstacles_at(k) is held
