"""troop.core.space and the 3-D planner: the Fibonacci contour, headings, the 3-D perturbation,
eq. (12) on balls, the safe-distance shift in 3-D, and a straight run with obstacles far away."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from troop.app.configs import compose_config
from troop.config.schema import ObstacleCombine, PerturbationConfig, PerturbationSide
from troop.core.behaviour import draw_perturbation, perturbation_steps, safe_distance_shift
from troop.core.geometry import sample_contour, unit_vectors
from troop.core.judge import trajectory
from troop.core.peaks import peaks_on_contour
from troop.core.scenario import build_scenario
from troop.core.space import (
    contour_angles,
    contour_directions,
    fibonacci_directions,
    heading_vectors,
    kept_headings,
    random_directions,
    sphere_points,
    toward,
)
from troop.core.world import Obstacles, obstacle_map


def angles_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K, 3) unit vectors, (K, 3) unit vectors -> (K,) the angles between them."""
    return 2.0 * np.arcsin(np.clip(np.linalg.norm(a - b, axis=1) / 2.0, 0.0, 1.0))


# --- the Fibonacci lattice -------------------------------------------------------------------


def test_the_lattice_by_hand_for_four_directions():
    """z_m = 1 - (2m + 1)/4 = 3/4, 1/4, -1/4, -3/4; phi_m = m pi (3 - sqrt 5)."""
    directions = fibonacci_directions(4)
    np.testing.assert_allclose(directions[:, 2], [0.75, 0.25, -0.25, -0.75])
    golden = math.pi * (3.0 - math.sqrt(5.0))
    rho = math.sqrt(1.0 - 0.25**2)
    np.testing.assert_allclose(
        directions[1], [rho * math.cos(golden), rho * math.sin(golden), 0.25]
    )
    np.testing.assert_allclose(directions[0, :2], [math.sqrt(1.0 - 0.75**2), 0.0], atol=1e-15)


@settings(max_examples=30, deadline=None)
@given(st.integers(min_value=8, max_value=2000))
def test_the_lattice_spreads_its_directions_evenly(n):
    """Unit vectors; every direction's nearest neighbour between 3.0/sqrt(N) and 3.6/sqrt(N)
    radians away (the spacing of N equal cells of area 4 pi / N is about 3.8/sqrt(N)), so none
    crowds another and none stands apart; their mean is within 0.3 / N of the centre."""
    directions = fibonacci_directions(n)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0)
    _, index = cKDTree(directions).query(directions, k=2)
    nearest = angles_between(directions, directions[index[:, 1]])
    assert nearest.max() <= 3.6 / math.sqrt(n)
    assert nearest.min() >= 3.0 / math.sqrt(n)
    assert np.abs(directions.mean(axis=0)).max() < 0.3 / n


@pytest.mark.parametrize("n", [72, 200])
def test_every_direction_of_the_sphere_is_near_a_lattice_direction(n):
    """The covering radius: 100,000 random directions are all within 2.8/sqrt(N) radians of a
    lattice direction (the contour misses no heading by more than that: 0.33 rad at N = 72)."""
    probes = sphere_points(np.random.default_rng(0).random((2, 100_000)))
    _, index = cKDTree(fibonacci_directions(n)).query(probes)
    assert angles_between(probes, fibonacci_directions(n)[index]).max() <= 2.8 / math.sqrt(n)


def test_the_plane_keeps_its_contour_bit_for_bit():
    np.testing.assert_array_equal(contour_directions(72), unit_vectors(contour_angles(72)))
    np.testing.assert_array_equal(contour_directions(72, 2), contour_directions(72))
    assert contour_directions(36, 3).shape == (36, 3)
    assert not contour_directions(36, 3).flags.writeable


# --- headings -------------------------------------------------------------------------------


def test_headings_toward_offsets():
    offsets = np.array([[3.0, 4.0], [0.0, 0.0], [-1.0, 0.0]])
    np.testing.assert_array_equal(toward(offsets), np.arctan2(offsets[:, 1], offsets[:, 0]))
    space = np.array([[0.0, 3.0, 4.0], [0.0, 0.0, 0.0], [-2.0, 0.0, 0.0]])
    np.testing.assert_allclose(toward(space), [[0.0, 0.6, 0.8], [1.0, 0.0, 0.0], [-1.0, 0, 0]])


def test_heading_vectors_and_kept_headings_in_both_shapes():
    np.testing.assert_allclose(
        heading_vectors(np.array([0.0, np.pi / 2])), [[1, 0], [0, 1]], atol=1e-16
    )
    units = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    assert heading_vectors(units) is units
    moving = np.array([True, False])
    np.testing.assert_array_equal(kept_headings(moving, units, -units), [[0, 0, 1], [-1, 0, 0]])
    np.testing.assert_array_equal(
        kept_headings(moving, np.array([1.0, 2.0]), np.array([3.0, 4.0])), [1.0, 4.0]
    )


def test_random_directions_are_uniform_on_the_sphere():
    """E[u] = 0 and E[u_i^2] = 1/3 for every axis (to 4 standard errors); the plane's draws
    are unit_vectors of U[0, 2 pi) headings, one draw each (the stream of moving obstacles)."""
    u = random_directions(np.random.default_rng(1), 200_000, 3)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)
    error = 4.0 / math.sqrt(len(u))
    assert np.abs(u.mean(axis=0)).max() < error
    assert np.abs((u**2).mean(axis=0) - 1.0 / 3.0).max() < error
    plane = random_directions(np.random.default_rng(2), 5, 2)
    headings = np.random.default_rng(2).uniform(0.0, 2.0 * np.pi, size=5)
    np.testing.assert_array_equal(plane, unit_vectors(headings))


# --- the perturbation (Steps 13-14) in 3-D ---------------------------------------------------

STEPS = np.array([0.1, 0.2, 0.15, 1.0])


@pytest.mark.parametrize("side", list(PerturbationSide))
def test_the_3d_perturbation_is_bounded_and_turns_every_way(side):
    config = PerturbationConfig(True, 0.1, side)
    rng = np.random.default_rng(3)
    headings = np.tile([1.0, 0.0, 0.0], (len(STEPS), 1))
    steps = np.array([perturbation_steps(rng, headings, STEPS, config) for _ in range(4000)])
    lengths = np.linalg.norm(steps, axis=2)  # (draws, m)
    assert np.all(lengths <= 0.1 * STEPS)
    assert lengths.max(axis=0).min() > 0.09 * STEPS.min()  # the range is filled
    units = (steps / lengths[..., None]).reshape(-1, 3)
    assert np.abs(units.mean(axis=0)).max() < 0.05  # no preferred direction, not even +x


def test_the_perturbation_draws_the_same_when_off():
    """Three draws per vehicle per step in 3-D (two in the plane), on or off: switching it
    off does not shift the stream."""
    headings = np.zeros((len(STEPS), 3))
    on, off = np.random.default_rng(4), np.random.default_rng(4)
    perturbation_steps(
        on, headings, STEPS, PerturbationConfig(True, 0.1, PerturbationSide.one_sided)
    )
    none = perturbation_steps(
        off, headings, STEPS, PerturbationConfig(False, 0.1, PerturbationSide.one_sided)
    )
    assert none is None
    assert on.random() == off.random() == np.random.default_rng(4).random((3 * len(STEPS) + 1,))[-1]


def test_the_plane_perturbation_is_the_old_one():
    config = PerturbationConfig(True, 0.1, PerturbationSide.symmetric)
    headings = np.array([0.0, 1.0, 2.0, 3.0])
    extra, offsets = draw_perturbation(np.random.default_rng(5), STEPS, config)
    expected = extra[:, None] * unit_vectors(headings + offsets)
    got = perturbation_steps(np.random.default_rng(5), headings, STEPS, config)
    np.testing.assert_array_equal(got, expected)


# --- eq. (12) on balls ------------------------------------------------------------------------

BALLS = Obstacles(
    np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 2.0]]), np.array([2.0, 5.0]), np.array([1.0, 3.0])
)


def test_eq12_in_3d_by_hand():
    """At (1, 2, 2): 2 exp(-9/1) + 5 exp(0); at the origin: 2 + 5 exp(-9/9); max: the larger."""
    points = np.array([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0]])
    summed = obstacle_map(points, BALLS, ObstacleCombine.sum)
    np.testing.assert_allclose(summed, [2.0 * math.exp(-9.0) + 5.0, 2.0 + 5.0 * math.exp(-1.0)])
    largest = obstacle_map(points, BALLS, ObstacleCombine.max)
    np.testing.assert_allclose(largest, [5.0, 2.0])


def test_the_3d_contour_costs_are_eq12_at_the_contour_points():
    positions = np.array([[0.5, 0.5, 0.5], [2.0, 1.0, 3.0]])
    directions = contour_directions(72, 3)
    owner = np.array([0, 0, 1, 1])
    peaks = np.concatenate([BALLS.centres, BALLS.centres])
    got = peaks_on_contour(
        positions,
        directions,
        1.5,
        owner,
        peaks,
        np.tile(BALLS.widths, 2),
        np.tile(BALLS.weights, 2),
        ObstacleCombine.sum,
    )
    points = sample_contour(positions, directions, 1.5)  # (m, N, 3)
    np.testing.assert_allclose(got, obstacle_map(points, BALLS, ObstacleCombine.sum), rtol=1e-12)


# --- the safe-distance shift in 3-D (Step 10) --------------------------------------------------


def test_the_3d_shift_by_hand():
    """(0, 0, 0) and (0.3, 0.1, 0.5), safe 0.8: the largest separation is along z (0.5), the
    one across it sqrt(0.3^2 + 0.1^2) = sqrt(0.1); s = sqrt(0.64 - 0.1) - 0.5, half each."""
    positions = np.array([[0.0, 0.0, 0.0], [0.3, 0.1, 0.5]])
    moved = safe_distance_shift(positions, np.array([True, True]), 0.8)
    s = math.sqrt(0.64 - 0.1) - 0.5
    np.testing.assert_allclose(moved, [[0.0, 0.0, -s / 2], [0.3, 0.1, 0.5 + s / 2]])
    assert np.linalg.norm(moved[1] - moved[0]) == pytest.approx(0.8)


def test_the_3d_shift_moves_only_the_free_vehicle_along_its_largest_axis():
    """(1, 1, 1) parked, (1, 0.4, 1.2) free: the largest separation is along y (-0.6), across
    it 0.2; the free one takes all of s = sqrt(0.64 - 0.04) - 0.6 toward -y."""
    positions = np.array([[1.0, 1.0, 1.0], [1.0, 0.4, 1.2]])
    moved = safe_distance_shift(positions, np.array([False, True]), 0.8)
    s = math.sqrt(0.64 - 0.04) - 0.6
    np.testing.assert_allclose(moved, [[1.0, 1.0, 1.0], [1.0, 0.4 - s, 1.2]])


# --- a 3-D run ----------------------------------------------------------------------------------


def straight_run(goal: list[float], *extra: str) -> tuple[np.ndarray, int]:
    """One drone from (0, 0, 8) to `goal` with every obstacle far away, no perturbation ->
    its (K+1, 3) positions and steps."""
    config = compose_config(
        "scenario=aerial",
        "scenario.starts=[[0,0,8]]",
        f"scenario.goals=[{goal}]",
        "scenario.vehicle_goal=[0]",
        "scenario.obstacles.count=0",
        "scenario.obstacles.fixed=[{centre:[-14,-14,1],weight:8,width:1},{centre:[14,-14,15],weight:8,width:1}]",
        "scenario.step_range=[0.2,0.2]",
        "planner.perturbation.enabled=false",
        *extra,
    )
    _, positions, tally = trajectory(config, 0)
    return positions[:, 0], tally.steps


def test_with_obstacles_far_away_a_drone_flies_straight_along_a_contour_direction():
    """A goal 10.1 away along a direction of the lattice (u_36 of 72, near the horizon): every
    step is 0.2 along it (the goal term's minimum), to within rounding, and the drone arrives
    (within 1.0) in ceil(9.1 / 0.2) = 46 steps."""
    u = contour_directions(72, 3)[36]
    goal = (np.array([0.0, 0.0, 8.0]) + 10.1 * u).tolist()
    positions, steps = straight_run(goal)
    assert steps == 46
    offsets = positions - positions[0]
    np.testing.assert_allclose(offsets, np.arange(len(positions))[:, None] * 0.2 * u, atol=1e-12)


def test_with_obstacles_far_away_a_drone_flies_about_straight_to_any_goal():
    """To a goal off the lattice the drone zigzags between lattice directions: it arrives, its
    path is at most 1 / cos(covering radius 0.33) = 1.06 times the straight line, and it never
    strays more than half the contour radius from it."""
    positions, _ = straight_run([9.0, -6.0, 12.0])
    goal = np.array([9.0, -6.0, 12.0])
    line = goal - positions[0]
    length = np.linalg.norm(np.diff(positions, axis=0), axis=1).sum()
    assert np.linalg.norm(positions[-1] - goal) <= 1.0
    assert length <= 1.06 * (np.linalg.norm(line) - 1.0) + 0.2
    t = np.clip((positions - positions[0]) @ line / (line @ line), 0.0, 1.0)
    stray = np.linalg.norm(positions - positions[0] - t[:, None] * line, axis=1)
    assert stray.max() <= 0.5


@pytest.mark.parametrize("kind", ["constant_velocity", "random_walk"])
def test_moving_balls_stay_in_the_box_at_their_speeds(kind):
    """3-D obstacles moving at speeds in [0.5, 1] per step, reflected at the box's six faces."""
    config = compose_config(
        "scenario=aerial",
        f"scenario.obstacles.motion={kind}",
        "scenario.obstacles.speed_range=[0.5,1.0]",
    )
    world = build_scenario(config.scenario, 7).world
    track = np.stack([world.obstacles_at(k).centres for k in range(300)])  # (K, n, 3)
    assert world.workspace.contains(track).all()
    speeds = np.linalg.norm(np.diff(track, axis=0), axis=2)
    assert speeds.max() <= 1.0 + 1e-12
    assert np.ptp(track[:, :, 2]) > 10.0  # they move up and down too
