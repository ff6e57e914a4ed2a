"""troop.core.judge: the verdict of known positions, and the shipped tuned scenarios (two_groups,
unknown, moving) judged over seeds 0..19."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from support.hand_log import NO_OBSTACLES, hand_scenario, write_log
from support.runs import simulated

from pipelines.metrics import StuckRule, metrics
from troop.config.schema import Config
from troop.core.judge import Verdict, judge, path_ratios, run_seeds, trajectory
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
        mean_path_ratio=pytest.approx(8.0 / 7.5),  # vehicle 0: 4 + 0.5 + 3.5 over 8 - 0.5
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


def test_path_ratio_is_the_path_over_the_distance_less_the_tolerance() -> None:
    # vehicle 0: (0,0) -> (3,0) -> (3,4), 7 along a straight 5 - 1; vehicle 1 never arrives;
    # vehicle 2 starts within the tolerance of its goal (nothing to cover)
    positions = np.array(
        [
            [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]],
            [[3.0, 0.0], [11.0, 0.0], [20.0, 0.0]],
            [[3.0, 4.0], [12.0, 0.0], [20.0, 0.0]],
        ]
    )
    targets = np.array([[3.0, 4.0], [30.0, 0.0], [20.5, 0.0]])
    arrived = np.array([True, False, True])
    ratios = path_ratios(positions, targets, arrived, goal_tolerance=1.0)
    np.testing.assert_allclose(ratios, [7.0 / 4.0, np.nan, np.nan])
    np.testing.assert_allclose(path_ratios(positions, targets, arrived, None)[0], 7.0 / 5.0)


def test_the_judges_mean_path_ratio_is_the_metrics_stages(tmp_path: Path) -> None:
    # vehicle 0 arrives (within 0.5 of (3, 1)) after a detour, vehicle 1 arrives straight,
    # vehicle 2 never does: the tuning objective and the comparison tables agree
    scenario = hand_scenario(
        np.array([[0.0, 0.0], [0.0, 5.0], [0.0, -5.0]]),
        np.array([[3.0, 1.0], [2.0, 5.0], [9.0, -5.0]]),
        NO_OBSTACLES,
    )
    poses = np.array(
        [
            [[0.0, 0.0], [0.0, 5.0], [0.0, -5.0]],
            [[1.0, -1.0], [1.0, 5.0], [1.0, -5.0]],
            [[2.0, 0.0], [1.6, 5.0], [2.0, -5.0]],
            [[3.0, 0.6], [1.6, 5.0], [2.0, -5.0]],
        ]
    )
    verdict = judge(scenario, poses, np.array([3, 2, -1]))
    logged = metrics(write_log(tmp_path / "run", scenario, poses), StuckRule(3, 0.5))
    assert verdict.mean_path_ratio == pytest.approx(logged["mean_path_ratio"], rel=1e-12)
    assert verdict.mean_path_ratio > 1.0


def test_trajectory_is_the_simulated_run_of_the_config(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("scenario.max_steps=25")
    scenario, positions, tally = trajectory(config, 4)
    expected_tally, expected, _ = simulated(build_scenario(config.scenario, 4), config.planner, 4)
    np.testing.assert_array_equal(positions, expected)
    assert positions.shape == (26, scenario.n_vehicles, 2)
    assert tally.steps == expected_tally.steps == 25


@pytest.mark.parametrize("name", ["two_groups", "unknown", "moving", "aerial"])
def test_the_tuned_scenarios_succeed_on_at_least_19_of_20_seeds(
    compose_config: Callable[..., Config], name: str
) -> None:
    config = compose_config(f"scenario={name}")
    verdicts = run_seeds(config, range(20))
    assert len(verdicts) == 20
    failures = [(seed, v) for seed, v in enumerate(verdicts) if not v.success]
    assert len(failures) <= 1, failures
