"""troop.core.motion: moving obstacles stay inside the workspace, reflected at its bounds, and
each kind of motion keeps its speeds; the world hands out each step's centres."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from troop.config.schema import Config, ObstacleMotion
from troop.core.motion import ObstacleTrack, reflect
from troop.core.scenario import build_scenario

LOWER, UPPER = np.array([0.0, -1.0]), np.array([10.0, 1.0])


def test_a_centre_past_a_bound_is_mirrored_and_its_velocity_flips() -> None:
    centres = np.array([[10.5, 0.0], [-0.25, 0.5], [5.0, 1.75], [23.0, -3.5]])
    velocity = np.array([[1.0, 0.0], [-0.5, 0.1], [0.0, 1.0], [20.0, -4.0]])
    folded, flipped = reflect(centres, velocity, LOWER, UPPER)
    # 10.5 -> 9.5; -0.25 -> 0.25; y 1.75 -> 0.25; x 23 -> -3 -> 3 and y -3.5 -> 1.5 -> 0.5
    # (both mirrored twice: the velocity keeps its sign)
    np.testing.assert_allclose(folded, [[9.5, 0.0], [0.25, 0.5], [5.0, 0.25], [3.0, 0.5]])
    np.testing.assert_array_equal(flipped, [[-1.0, 0.0], [0.5, 0.1], [0.0, -1.0], [20.0, -4.0]])


def track(kind: ObstacleMotion, speeds: list[float], seed: int = 0) -> ObstacleTrack:
    start = np.array([[1.0, 0.0], [9.0, 0.5], [5.0, -0.9]])  # near the bounds
    return ObstacleTrack(kind, LOWER, UPPER, speeds, np.random.default_rng(seed), [start])


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from([ObstacleMotion.constant_velocity, ObstacleMotion.random_walk]),
    top=st.floats(0.0, 30.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_obstacles_never_leave_the_workspace(kind: ObstacleMotion, top: float, seed: int) -> None:
    moving = track(kind, [0.0, top], seed)
    for k in range(60):
        centres = moving.at(k)
        assert np.all((centres >= LOWER) & (centres <= UPPER))


def test_constant_velocity_keeps_each_speed_and_a_straight_line_between_bounds() -> None:
    start = np.array([[5.0, 0.0], [4.0, 0.2], [6.0, -0.2]])  # 0.4 or more from every bound
    rng = np.random.default_rng(1)
    moving = ObstacleTrack(
        ObstacleMotion.constant_velocity, LOWER, UPPER, [0.01, 0.02], rng, [start]
    )
    speeds = np.linalg.norm(moving.velocity, axis=1)
    assert np.all((speeds >= 0.01) & (speeds <= 0.02))
    steps = np.diff(np.stack([moving.at(k) for k in range(20)]), axis=0)
    np.testing.assert_allclose(np.linalg.norm(steps, axis=2), np.tile(speeds, (19, 1)))
    np.testing.assert_allclose(steps, np.tile(moving.velocity, (19, 1, 1)))  # no bound reached


def test_a_random_walk_takes_a_new_heading_every_step() -> None:
    start = np.array([[5.0, 0.0], [4.0, 0.2], [6.0, -0.2]])  # 5 steps from every bound
    rng = np.random.default_rng(0)
    moving = ObstacleTrack(ObstacleMotion.random_walk, LOWER, UPPER, [0.05, 0.05], rng, [start])
    steps = np.diff(np.stack([moving.at(k) for k in range(6)]), axis=0)
    np.testing.assert_allclose(np.linalg.norm(steps, axis=2), 0.05)
    assert len({tuple(np.round(step[0], 12)) for step in steps}) == len(steps)


def test_any_step_can_be_asked_again_in_any_order() -> None:
    moving = track(ObstacleMotion.random_walk, [0.0, 0.3])
    late = moving.at(30).copy()
    assert np.array_equal(moving.at(3), track(ObstacleMotion.random_walk, [0.0, 0.3]).at(3))
    assert np.array_equal(moving.at(30), late)


def test_a_moving_world_starts_where_the_static_one_is(
    compose_config: Callable[..., Config],
) -> None:
    static = build_scenario(compose_config("scenario=two_groups").scenario, 3)
    moving = build_scenario(compose_config("scenario=moving").scenario, 3)
    assert not static.world.moving and moving.world.moving
    np.testing.assert_array_equal(
        moving.world.obstacles_at(0).centres, static.world.obstacles.centres
    )
    assert not np.array_equal(moving.world.obstacles_at(50).centres, static.world.obstacles.centres)
    np.testing.assert_array_equal(
        moving.world.obstacles_at(50).widths, static.world.obstacles.widths
    )
    assert static.world.obstacles_at(50) is static.world.obstacles


def test_motion_draws_from_its_own_stream(compose_config: Callable[..., Config]) -> None:
    """Moving the obstacles leaves the obstacles' placement and the speeds as they were."""
    static = build_scenario(compose_config("scenario=two_groups").scenario, 5)
    moving = build_scenario(compose_config("scenario=moving").scenario, 5)
    np.testing.assert_array_equal(static.steps, moving.steps)
    np.testing.assert_array_equal(static.world.obstacles.weights, moving.world.obstacles.weights)
