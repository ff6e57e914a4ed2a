"""troop.core.sensing: what each vehicle knows (eq. 13's M_l, memory none/own/shared), the noisy
estimates and their widening, and that sensing everything exactly is full knowledge."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from troop.config.schema import Config, SensingConfig, SensingMemory
from troop.core.loop import run_steps
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.sensing import RangeSensing
from troop.core.state import StepRecord
from troop.core.world import Obstacles


def records(config: Config, steps: int = 400) -> list[StepRecord]:
    config = replace(config, scenario=replace(config.scenario, max_steps=steps))
    scenario = build_scenario(config.scenario, config.seed)
    return list(run_steps(config, scenario, make_planner(config.planner, scenario)))


def sensing(
    memory: SensingMemory = SensingMemory.shared, range: float = 4.0, position_noise: float = 0.0
) -> SensingConfig:
    return SensingConfig(range, memory, None, position_noise, widening=2.0)


def wandering(m: int = 5, steps: int = 40, seed: int = 0) -> np.ndarray:
    """(steps, m, 2) positions of a random walk across two_groups' obstacle band."""
    rng = np.random.default_rng(seed)
    start = np.column_stack([np.linspace(-12, 12, m), np.full(m, -10.0)])
    return start + np.cumsum(
        rng.normal(0.0, 0.6, size=(steps, m, 2)) + np.array([0.0, 0.5]), axis=0
    )


def world_obstacles(compose_config: Callable[..., Config]) -> Obstacles:
    return build_scenario(compose_config("scenario=two_groups").scenario, 3).world.obstacles


def test_with_memory_none_the_obstacle_term_vanishes_exactly_out_of_range(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config(
        "scenario=unknown", "seed=3", "sensing.memory=none", "sensing.range=2.5"
    )
    sensed_rows = blind_rows = 0
    for record in records(config)[:-1]:
        assert record.perception is not None and record.costs is not None
        local = record.perception.in_range
        assert local is not None
        blind = ~local.any(axis=1)
        assert np.all(record.costs.obstacle[blind] == 0.0)
        assert np.all(record.costs.obstacle[~blind].max(axis=1) > 0.0)
        blind_rows, sensed_rows = blind_rows + blind.sum(), sensed_rows + (~blind).sum()
    assert blind_rows > 0 and sensed_rows > 0  # both cases were tried


def test_m_l_is_every_obstacle_within_range(compose_config: Callable[..., Config]) -> None:
    obstacles = world_obstacles(compose_config)
    sensor = RangeSensing(sensing(range=3.0), 5, obstacles, False, np.random.default_rng(0))
    for k, positions in enumerate(wandering()):
        local = sensor.observe(k, positions, obstacles).in_range
        distance = np.linalg.norm(positions[:, None] - obstacles.centres[None], axis=2)
        np.testing.assert_array_equal(local, distance <= 3.0)


def test_shared_memory_is_the_union_of_every_vehicles_own(
    compose_config: Callable[..., Config],
) -> None:
    obstacles = world_obstacles(compose_config)
    rng = np.random.default_rng
    own = RangeSensing(sensing(memory=SensingMemory.own), 5, obstacles, False, rng(0))
    shared = RangeSensing(sensing(memory=SensingMemory.shared), 5, obstacles, False, rng(0))
    none = RangeSensing(sensing(memory=SensingMemory.none), 5, obstacles, False, rng(0))
    grew = False
    for k, positions in enumerate(wandering()):
        mine = own.observe(k, positions, obstacles).obstacles.known
        ours = shared.observe(k, positions, obstacles).obstacles.known
        now = none.observe(k, positions, obstacles)
        assert mine is not None and ours is not None
        np.testing.assert_array_equal(ours, np.tile(mine.any(axis=0), (5, 1)))
        np.testing.assert_array_equal(now.obstacles.known, now.in_range)
        assert np.all(mine >= now.in_range)  # own memory keeps what is in range
        grew |= bool((mine & ~now.in_range).any())
    assert grew  # a vehicle remembered an obstacle out of range


def test_without_noise_the_estimates_are_the_true_centres_and_widths(
    compose_config: Callable[..., Config],
) -> None:
    obstacles = world_obstacles(compose_config)
    for memory in SensingMemory:
        sensor = RangeSensing(sensing(memory=memory), 5, obstacles, False, np.random.default_rng(0))
        for k, positions in enumerate(wandering()):
            view = sensor.observe(k, positions, obstacles).obstacles
            owner, peak = view.within(positions, 1.0, None)
            centres, widths, weights = view.peaks(owner, peak)
            np.testing.assert_array_equal(centres, obstacles.centres[peak])
            np.testing.assert_array_equal(widths, obstacles.widths[peak])
            np.testing.assert_array_equal(weights, obstacles.weights[peak])


def test_a_static_obstacle_is_estimated_by_the_mean_of_its_sightings() -> None:
    """One vehicle standing still sees one obstacle K times: the estimate is the mean of the K
    noisy sightings, sigma_est = sigma / sqrt(K), v' = sqrt(v^2 + 2 sigma_est^2)."""
    obstacles = Obstacles(np.array([[1.0, 0.0]]), np.array([5.0]), np.array([1.5]))
    sigma, here = 0.3, np.zeros((1, 2))
    sensor = RangeSensing(
        sensing(memory=SensingMemory.own, position_noise=sigma),
        1,
        obstacles,
        False,
        np.random.default_rng(7),
    )
    draws = np.random.default_rng(7).standard_normal((400, 2)) * sigma + [1.0, 0.0]
    for k in range(400):
        view = sensor.observe(k, here, obstacles).obstacles
        count = k + 1
        np.testing.assert_allclose(view.centres.reshape(2), draws[:count].mean(axis=0), rtol=1e-12)
        np.testing.assert_allclose(
            view.widths.reshape(()), np.sqrt(1.5**2 + 2.0 * sigma**2 / count), rtol=1e-12
        )
    assert np.linalg.norm(view.centres.reshape(2) - [1.0, 0.0]) < 4 * sigma / np.sqrt(400)


@pytest.mark.parametrize("scenario", ["two_groups", "moving"])
def test_sensing_everything_exactly_is_full_knowledge(
    compose_config: Callable[..., Config], scenario: str
) -> None:
    """Range sensing of every obstacle without noise (a huge range, the troop's map) plans
    exactly as full knowledge, moving obstacles predicted the same way."""
    full = records(compose_config(f"scenario={scenario}", "seed=4"), 300)
    sensed = records(
        compose_config(
            f"scenario={scenario}", "seed=4", "sensing.range=100000", "sensing.neighbour_range=1e5"
        ),
        300,
    )
    assert len(full) == len(sensed)
    for a, b in zip(full, sensed, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
        if a.costs is not None and b.costs is not None:
            np.testing.assert_array_equal(a.costs.composite, b.costs.composite)


def test_a_neighbour_out_of_sight_adds_no_neighbour_cost(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("scenario=two_groups", "seed=3", "sensing.neighbour_range=3.5")
    for record in records(config, 120)[:-1]:
        assert record.costs is not None
        gap = np.linalg.norm(record.positions[:, None] - record.positions[None], axis=2)
        np.fill_diagonal(gap, np.inf)
        alone = gap.min(axis=1) > 3.5
        assert np.all(record.costs.neighbour[alone] == 0.0)


def test_every_option_on_is_deterministic(compose_config: Callable[..., Config]) -> None:
    overrides = (
        "scenario=moving",
        "seed=11",
        "scenario.obstacles.motion=random_walk",
        "sensing.range=5",
        "sensing.memory=own",
        "sensing.position_noise=0.3",
        "sensing.neighbour_range=6",
    )
    first, second = (
        records(compose_config(*overrides), 150),
        records(compose_config(*overrides), 150),
    )
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
        assert a.obstacles is not None and b.obstacles is not None
        np.testing.assert_array_equal(a.obstacles.centres, b.obstacles.centres)
        if a.costs is not None and b.costs is not None:
            np.testing.assert_array_equal(a.costs.composite, b.costs.composite)


def test_a_moving_obstacle_in_view_is_predicted_with_the_predictions_sigma() -> None:
    """Seen at k - 1 and k, one sighting each: planned at 2 m_k - m_(k-1), whose sigma is
    sqrt(4 sigma^2 + sigma^2); at its first sighting, the sighting itself with sigma."""
    obstacles = Obstacles(np.array([[0.0, 0.0]]), np.array([5.0]), np.array([1.0]))
    sigma, here = 0.2, np.array([[3.0, 0.0]])
    config = sensing(memory=SensingMemory.own, range=100.0, position_noise=sigma)
    sensor = RangeSensing(config, 1, obstacles, True, np.random.default_rng(1))
    draws = np.random.default_rng(1).standard_normal((3, 2)) * sigma
    widths = []
    for k in range(3):
        moved = replace(obstacles, centres=obstacles.centres + np.array([0.1 * k, 0.0]))
        view = sensor.observe(k, here, moved).obstacles
        sighting = moved.centres[0] + draws[k]
        if k:
            previous = obstacles.centres[0] + np.array([0.1 * (k - 1), 0.0]) + draws[k - 1]
            np.testing.assert_allclose(view.centres.reshape(2), 2 * sighting - previous)
        widths.append(float(view.widths.reshape(())))
    np.testing.assert_allclose(widths[0], np.sqrt(1.0 + 2.0 * sigma**2))
    np.testing.assert_allclose(widths[1:], np.sqrt(1.0 + 2.0 * 5.0 * sigma**2))


def test_sensing_a_world_without_obstacles(compose_config: Callable[..., Config]) -> None:
    config = compose_config(
        "sensing=local", "sensing.position_noise=0.1", "scenario.obstacles.count=0"
    )
    for record in records(config, 20)[:-1]:
        assert record.costs is not None and np.all(record.costs.obstacle == 0.0)
