"""troop.core.proximity: the shared pair searches give what each user's own KD-tree gave (the
pairs, the smallest separation, the neighbour pairs, the safe-distance shift) bit for bit, and
with world labels every world gets what it gets alone (hypothesis over random troops with
coincident vehicles and vehicles exactly a radius apart, as near as rounding allows)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from troop.core.behaviour import safe_distance_shift
from troop.core.planners.contour import neighbour_pairs
from troop.core.proximity import DENSE, Proximity

PROFILE = settings(max_examples=60, deadline=None, derandomize=True, database=None)
RADII = [0.05, 0.8, 3.0]

Troop = tuple[np.ndarray, np.ndarray, np.ndarray, float]


@st.composite
def troops(draw: st.DrawFn) -> Troop:
    """Flattened worlds: (m, 2) positions, (m, 2) predicted, (m,) world labels (world w holds a
    contiguous block of vehicles, as a batch lays them out), and a radius."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    sizes = draw(st.lists(st.integers(1, 25), min_size=1, max_size=4))
    half = draw(st.sampled_from([1.0, 6.0, 30.0]))
    radius = draw(st.sampled_from(RADII))
    m = sum(sizes)
    positions = rng.uniform(-half, half, (m, 2))
    twins = rng.random(m) < 0.1  # on top of vehicle 0 of the batch, or `radius` from it
    positions[twins] = positions[0]
    rim = rng.random(m) < 0.2
    angle = rng.uniform(0, 2 * np.pi, m)
    positions[rim] = positions[0] + radius * np.column_stack([np.cos(angle), np.sin(angle)])[rim]
    predicted = positions + rng.normal(0.0, 0.2, (m, 2))
    return positions, predicted, np.repeat(np.arange(len(sizes)), sizes), radius


def blocks(world: np.ndarray) -> list[np.ndarray]:
    """The vehicles of each world, in order."""
    return [np.flatnonzero(world == w) for w in range(world.max() + 1)]


def alone(world: np.ndarray, results: list[np.ndarray]) -> np.ndarray:
    """Each world's pairs (indices within the world) as indices into the batch, stacked."""
    return np.concatenate(
        [r.reshape(-1, 2) + v[0] for r, v in zip(results, blocks(world), strict=True)]
    )


def tree_pairs(positions: np.ndarray, radius: float) -> np.ndarray:
    """The pairs as the safe-distance shift found them before (its own tree)."""
    pairs = cKDTree(positions, balanced_tree=False).query_pairs(radius, output_type="ndarray")
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def tree_smallest(positions: np.ndarray) -> float:
    """The smallest separation as troop.core.loop found it before (its own tree)."""
    if len(positions) < 2:
        return float("inf")
    distances, _ = cKDTree(positions).query(positions, k=2)
    return float(np.asarray(distances)[:, 1].min())


@PROFILE
@given(troops())
def test_pairs_and_smallest_match_a_tree_of_their_own(troop: Troop) -> None:
    positions, _, _, radius = troop
    proximity = Proximity(positions)
    assert np.array_equal(proximity.pairs(radius), tree_pairs(positions, radius))
    assert proximity.smallest().tolist() == [tree_smallest(positions)]


@PROFILE
@given(troops())
def test_every_world_gets_what_it_gets_alone(troop: Troop) -> None:
    positions, _, world, radius = troop
    proximity = Proximity(positions, world)
    each = blocks(world)
    expected = alone(world, [tree_pairs(positions[v], radius) for v in each])
    assert np.array_equal(proximity.pairs(radius), expected)
    assert proximity.smallest().tolist() == [tree_smallest(positions[v]) for v in each]


@PROFILE
@given(troops(), st.sampled_from([None, 1.5]))
def test_neighbour_pairs_per_world_as_alone(troop: Troop, seen: float | None) -> None:
    positions, predicted, world, radius = troop
    got = neighbour_pairs(positions, predicted, radius, seen, Proximity(positions, world))
    each = [neighbour_pairs(positions[v], predicted[v], radius, seen) for v in blocks(world)]
    assert np.array_equal(got, alone(world, each))


@PROFILE
@given(troops())
def test_safe_distance_shift_per_world_as_alone(troop: Troop) -> None:
    positions, _, world, radius = troop
    movable = np.arange(len(positions)) % 3 != 0
    got = safe_distance_shift(positions, movable, radius, Proximity(positions, world))
    each = [safe_distance_shift(positions[v], movable[v], radius) for v in blocks(world)]
    assert np.array_equal(got, np.concatenate(each))


@PROFILE
@given(troops(), st.sampled_from([0.0, 0.01, 0.3, 2.0]), st.sampled_from([1.0, 1.5, 4.0]))
def test_moved_vehicles_get_the_pairs_of_a_tree_of_their_own(
    troop: Troop, step: float, wider: float
) -> None:
    """After every vehicle moves up to `step`: from the first pose's pairs when they cover the
    new search (a search `wider` times as far there), else from a new tree."""
    positions, predicted, world, radius = troop
    moved = positions + step * (predicted - positions)
    first = Proximity(positions, world)
    first.pairs(wider * radius)
    after = first.moved(moved)
    each = blocks(world)
    expected = alone(world, [tree_pairs(moved[v], radius) for v in each])
    assert np.array_equal(after.pairs(radius), expected)
    assert after.smallest().tolist() == [tree_smallest(moved[v]) for v in each]


@PROFILE
@given(troops(), st.integers(0, 2**32 - 1))
def test_poses_moved_from_pose_to_pose_get_the_pairs_of_trees_of_their_own(
    troop: Troop, seed: int
) -> None:
    """Five poses, each moved from the one before by up to a tenth of the radius: every pose's
    pairs and separations are those of a tree of its own, whether they come from the first
    pose's tree (within its SKIN) or from a new one."""
    positions, _, world, radius = troop
    rng = np.random.default_rng(seed)
    proximity = Proximity(positions, world)
    for _ in range(5):
        positions = positions + rng.uniform(-0.1, 0.1, positions.shape) * radius
        proximity = proximity.moved(positions)
        each = blocks(world)
        expected = alone(world, [tree_pairs(positions[v], radius) for v in each])
        assert np.array_equal(proximity.pairs(radius), expected)
        assert proximity.smallest().tolist() == [tree_smallest(positions[v]) for v in each]


@PROFILE
@given(st.integers(0, 2**32 - 1), st.integers(1, 6), st.integers(1, DENSE), st.booleans())
def test_small_worlds_of_one_size_get_the_pairs_and_separation_of_a_tree(
    seed: int, worlds: int, m: int, close: bool
) -> None:
    """Worlds of m <= DENSE vehicles each, world-major (a batch), or one world without labels
    (a run alone): their pairs and nearest pairs over all pairs of each world give every world
    the pairs and the separation a tree of its own gives, bit for bit (twins too), at this pose
    and a moved one."""
    rng = np.random.default_rng(seed)
    positions = rng.uniform(-30.0, 30.0, (worlds * m, 2)) * (0.01 if close else 1.0)
    positions[rng.random(worlds * m) < 0.1] = positions[0]
    world = np.repeat(np.arange(worlds), m)
    labelled = worlds > 1 or rng.random() < 0.5  # one world: labelled or not (a run alone)
    proximity = Proximity(positions, world if labelled else None)
    assert proximity.blocks() is not None
    expected = [tree_smallest(positions[v]) for v in blocks(world)]
    assert proximity.smallest().tolist() == expected
    for pose in (proximity, proximity.moved(positions + rng.normal(0.0, 0.3, positions.shape))):
        for radius in (0.5, 8.0, 40.0):
            each = [tree_pairs(pose.positions[v], radius) for v in blocks(world)]
            assert np.array_equal(pose.pairs(radius), alone(world, each))
        expected = [tree_smallest(pose.positions[v]) for v in blocks(world)]
        assert pose.smallest().tolist() == expected


def test_a_world_of_one_vehicle_has_no_separation_and_no_pairs() -> None:
    positions = np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 4.0], [0.0, 0.0]])
    proximity = Proximity(positions, np.array([0, 1, 1, 2]))
    assert proximity.smallest().tolist() == [np.inf, 5.0, np.inf]
    assert proximity.pairs(10.0).tolist() == [[1, 2]]
