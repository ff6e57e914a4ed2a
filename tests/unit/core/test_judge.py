"""troop.core.judge: the verdict of known positions, and the shipped tuned scenarios (two_groups,
unknown, moving) judged over seeds 0..19."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from support.hand_log import NO_OBSTACLES, hand_scenario
from support.runs import simulated

from troop.config.schema import Config
from troop.core.judge import Verdict, judge, run_seeds, trajectory
from troop.core.scenario import build_scenario
from troop.core.world import Obstacles


def test_verdict_of_known_positions() -> None:
    # radius 0.25 (contact below 0.5), core 1 width; one obstacle of width 2 at the origin
    obstacles = Obstacles(np.array([[0.0, 0.0]]), np.array([1.0]), np.array([2.0]))
    scenario = hand_scenario(
        np.array([[-5.0, 0.0], [5.0, 0.0]]), np.array([[3.0, 0.0], [9.0, 0.0]]), obstacles
    )
    positions = np.array(
        [
            [[-5.0, 0.0], [5.0, 0.0]],  # 10 apart; 2.5 widths from the centre
            [[-1.0, 0.0], [-0.6, 0.0]],  # 0.4 apart: a contact; 0.3 widths: inside the core
            [[-0.5, 0.0], [-1.5, 0.0]],  # 1.0 apart; 0.25 widths: inside the core again
            [[3.0, 0.0], [5.0, 0.0]],  # 2 apart; 1.5 widths
        ]
    )
    verdict = judge(scenario, positions, np.array([3, -1]))
    assert verdict == Verdict(
        arrived=False,
        min_separation=pytest.approx(0.4),
        contacts=1,
        min_core_clearance=pytest.approx(0.25),
        core_entries=2,
        parked_core_entries=0,
    )
    assert not verdict.success
    parked = judge(scenario, positions, np.array([1, -1]))  # vehicle 0 at its goal from pose 1
    assert parked.core_entries == parked.parked_core_entries == 2
    arrived = judge(scenario, positions, np.array([3, 2]))
    assert arrived.arrived and not arrived.success  # arrived, but with a contact and cores


def test_a_clean_run_succeeds_and_without_obstacles_clearance_is_infinite() -> None:
    scenario = hand_scenario(
        np.array([[0.0, 0.0], [0.0, 3.0]]), np.array([[2.0, 0.0], [2.0, 3.0]]), NO_OBSTACLES
    )
    positions = np.array([[[0.0, 0.0], [0.0, 3.0]], [[1.0, 0.0], [1.0, 3.0]]])
    verdict = judge(scenario, positions, np.array([1, 1]))
    assert verdict.arrived and verdict.contacts == 0 and verdict.core_entries == 0
    assert verdict.min_separation == pytest.approx(3.0)
    assert verdict.min_core_clearance == math.inf
    assert verdict.success
    assert not judge(scenario, positions, np.array([1, -1])).success  # one did not arrive


def test_trajectory_is_the_simulated_run_of_the_config(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("scenario.max_steps=25")
    scenario, positions, tally = trajectory(config, 4)
    expected_tally, expected, _ = simulated(build_scenario(config.scenario, 4), config.planner, 4)
    np.testing.assert_array_equal(positions, expected)
    assert positions.shape == (26, scenario.n_vehicles, 2)
    assert tally.steps == expected_tally.steps == 25


@pytest.mark.parametrize("name", ["two_groups", "unknown", "moving"])
def test_the_tuned_scenarios_succeed_on_at_least_19_of_20_seeds(
    compose_config: Callable[..., Config], name: str
) -> None:
    config = compose_config(f"scenario={name}")
    verdicts = run_seeds(config, range(20))
    assert len(verdicts) == 20
    failures = [(seed, v) for seed, v in enumerate(verdicts) if not v.success]
    assert len(failures) <= 1, failures
