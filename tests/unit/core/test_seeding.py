"""troop.core.seeding: one independent stream per purpose, so changing how much one purpose
draws (the obstacle count) leaves the others (speeds, layout) as they were."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from troop.config.schema import Config
from troop.core.scenario import build_scenario
from troop.core.seeding import PURPOSES, stream


def test_streams_differ_by_purpose_and_by_seed() -> None:
    draws = {
        (seed, purpose): tuple(stream(seed, purpose).random(4).tolist())
        for seed in (0, 1)
        for purpose in PURPOSES
    }
    assert len(set(draws.values())) == len(draws)


def test_the_first_four_streams_keep_their_spawn_keys() -> None:
    """New purposes go at the end: the streams of existing runs never move."""
    assert PURPOSES[:4] == ("obstacles", "speeds", "perturbation", "layout")
    assert {"obstacle_motion", "sensing"} <= set(PURPOSES[4:])


def test_a_stream_is_the_same_every_time_it_is_made() -> None:
    for purpose in PURPOSES:
        assert stream(7, purpose).random(3).tolist() == stream(7, purpose).random(3).tolist()


def test_obstacle_count_does_not_change_the_speeds(compose_config: Callable[..., Config]) -> None:
    eight = build_scenario(compose_config("scenario=two_groups").scenario, 7)
    three = build_scenario(
        compose_config("scenario=two_groups", "scenario.obstacles.count=3").scenario, 7
    )
    assert len(eight.world.obstacles) == 8
    assert len(three.world.obstacles) == 3
    np.testing.assert_array_equal(eight.steps, three.steps)
    assert np.all((eight.steps >= 0.1) & (eight.steps <= 0.2))
    assert len(set(eight.steps.tolist())) == 4  # random speeds, one per vehicle


def test_obstacle_count_does_not_change_the_generated_layout(
    compose_config: Callable[..., Config],
) -> None:
    overrides = ("scenario=swarm", "scenario.layout.n_vehicles=50")
    a = build_scenario(compose_config(*overrides).scenario, 2)
    b = build_scenario(compose_config(*overrides, "scenario.obstacles.count=2").scenario, 2)
    assert len(a.world.obstacles) != len(b.world.obstacles)
    np.testing.assert_array_equal(a.starts, b.starts)
    np.testing.assert_array_equal(a.targets, b.targets)
    np.testing.assert_array_equal(a.steps, b.steps)
