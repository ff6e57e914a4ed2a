"""Metrics of the unknown, changing world on hand-made logs whose answers are worked out by hand:
clearance and core entries against moving obstacles, discovery and incomplete maps with sensing,
and `stuck` without a goal tolerance."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from support.hand_log import NO_OBSTACLES, hand_scenario, moving, write_log
from support.mcap_log import read_log

from pipelines import vehicle_metrics
from pipelines.metrics import StuckRule, metrics
from pipelines.read import read_run
from troop.config.schema import SensingConfig, SensingMemory
from troop.core.world import Obstacles


def test_clearance_and_core_entries_are_judged_where_each_obstacle_is(tmp_path: Path) -> None:
    """The vehicle walks x = -5..5 along y = 0. Obstacle A (width 1) sits on its path at (2, 0)
    at pose 0 only, then at (2, 8); obstacle B (width 2) is at (0, -10) at pose 0, then at
    (0, 0.5). Judged at pose 0's centres: one core entry (x = 2, clearance 0). Judged where they
    are: three, at x = -1, 0, 1 (|(x, -0.5)| / 2 = 0.56, 0.25, 0.56), clearance 0.25."""
    obstacles = Obstacles(np.array([[2.0, 0.0], [0.0, -10.0]]), np.ones(2), np.array([1.0, 2.0]))
    scenario = hand_scenario(np.array([[-5.0, 0.0]]), np.array([[5.0, 0.0]]), obstacles)
    later = np.array([[2.0, 8.0], [0.0, 0.5]])
    centres = np.array([obstacles.centres, *[later] * 10])  # poses 0..10
    xs = np.arange(-5.0, 5.5, 1.0)
    poses = np.stack([xs, np.zeros_like(xs)], axis=1)[:, None, :]
    folder = write_log(tmp_path / "moving", moving(scenario, centres), poses)

    np.testing.assert_array_equal(read_run(folder).obstacle_poses, centres)
    summary = metrics(folder)
    vehicle = pd.read_parquet(folder / "vehicles.parquet").iloc[0]
    assert vehicle["steps_in_core"] == 3 and summary["steps_in_core"] == 3
    assert vehicle["min_clearance"] == pytest.approx(0.25)
    assert vehicle["arrived"] and not summary["success"]


SHARED = SensingConfig(
    range=2.0, memory=SensingMemory.shared, neighbour_range=None, position_noise=0.0, widening=2.0
)


def sensed_log(folder: Path, extra: list[list[float]]) -> Path:
    """Sensing range 2, shared memory. Vehicle 0 walks x = 0..6 along y = 0 (its goal (3, 0):
    it arrives at pose 3); vehicle 1 sits at (0, 5), at (-9, -9) at pose 3, at (0, 12.5) from
    pose 4. Obstacle A (3, 0) is first sensed at pose 1 (by vehicle 0 at x = 1), B (6, 1.5) at
    pose 5 (|(-1, -1.5)| = 1.80), C (-10, -10) at pose 3 (by vehicle 1, 1.41), D (0, 14) at
    pose 4 (1.5); `extra` obstacles are never sensed. Widths 0.5, weights 1."""
    centres = np.array([[3.0, 0.0], [6.0, 1.5], [-10.0, -10.0], [0.0, 14.0], *extra])
    n = len(centres)
    obstacles = Obstacles(centres, np.ones(n), np.full(n, 0.5))
    targets = np.array([[3.0, 0.0], [19.0, 19.0]])
    scenario = hand_scenario(np.array([[0.0, 0.0], [0.0, 5.0]]), targets, obstacles)
    walk = np.stack([np.arange(7.0), np.zeros(7)], axis=1)
    sits = np.array([[0.0, 5.0]] * 3 + [[-9.0, -9.0]] + [[0.0, 12.5]] * 3)
    return write_log(folder, scenario, np.stack([walk, sits], axis=1), sensing=SHARED)


def test_discovery_steps_of_a_sensed_run(tmp_path: Path) -> None:
    folder = sensed_log(tmp_path / "sensed", [[-19.0, 19.0]])
    summary = metrics(folder)
    assert summary["n_obstacles"] == 5
    assert summary["obstacle_discovery_steps"] == [1, 5, 3, 4, None]
    assert summary["obstacles_discovered"] == 4
    vehicles = pd.read_parquet(folder / "vehicles.parquet")
    assert vehicles["obstacles_sensed"].tolist() == [2, 2]
    first = [list(f) for f in vehicles["first_sensed"]]
    assert first == [[1, 5, -1, -1, -1], [-1, -1, 3, 4, -1]]
    # the fifth obstacle is never known: every step before arrival has an incomplete map
    assert vehicles["steps_incomplete_map"].tolist() == [3, 6]


def test_steps_planned_with_an_incomplete_map(tmp_path: Path) -> None:
    """The troop knows 0, 1, 1, 2, 3, 4, 4 of the four obstacles at poses 0..6: its map is
    complete from pose 5. Vehicle 0 plans until it arrives at pose 3 (steps 0, 1, 2), vehicle 1
    at every step (0..5)."""
    folder = sensed_log(tmp_path / "sensed", [])
    summary = metrics(folder)
    assert summary["obstacles_discovered"] == summary["n_obstacles"] == 4
    vehicles = pd.read_parquet(folder / "vehicles.parquet")
    assert vehicles["steps_incomplete_map"].tolist() == [3, 5]
    assert summary["steps_incomplete_map"] == 8


def test_the_sensing_read_back_matches_an_independent_decode(tmp_path: Path) -> None:
    folder = sensed_log(tmp_path / "sensed", [[-19.0, 19.0]])
    log, decoded = read_run(folder), read_log(folder / "run.mcap")
    assert log.sensing is not None
    np.testing.assert_array_equal(log.sensing.in_range, decoded.mask("in_range"))
    np.testing.assert_array_equal(log.sensing.known, decoded.mask("known"))
    np.testing.assert_array_equal(log.sensing.known.sum(axis=2)[:, 0], [0, 1, 1, 2, 3, 4, 4])
    estimates = decoded.estimates()  # both vehicles' costs are logged: their estimates too
    np.testing.assert_array_equal(log.sensing.centres, estimates[..., :2])
    np.testing.assert_array_equal(log.sensing.widths, estimates[..., 2])
    np.testing.assert_array_equal(np.isnan(log.sensing.widths), ~log.sensing.known)
    known = log.sensing.known[..., None]
    true = np.broadcast_to(log.world_array("obstacle_centres"), log.sensing.centres.shape)
    np.testing.assert_array_equal(np.where(known, log.sensing.centres, 0), np.where(known, true, 0))
    assert log.world["sensing"] == {
        "range": 2.0,
        "memory": "shared",
        "neighbour_range": None,
        "position_noise": 0.0,
        "widening": 2.0,
    }
    assert log.obstacle_poses is None and "obstacle_motion" not in log.world


def test_a_full_knowledge_log_has_no_sensing_metrics(tmp_path: Path) -> None:
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[3.0, 0.0]]), NO_OBSTACLES)
    folder = write_log(tmp_path / "full", scenario, np.array([[[0.0, 0.0]], [[1.0, 0.0]]]))
    summary = metrics(folder)
    assert summary["obstacles_discovered"] is None
    assert summary["obstacle_discovery_steps"] is None
    assert summary["steps_incomplete_map"] == 0
    vehicle = pd.read_parquet(folder / "vehicles.parquet").iloc[0]
    assert math.isnan(vehicle["obstacles_sensed"]) and vehicle["first_sensed"] is None


def test_stuck_without_a_goal_tolerance_is_no_progress_while_away(tmp_path: Path) -> None:
    """Unit steps (lambda = 1, no perturbation logged): within 1 of its goal a vehicle is at it.
    Window 3, progress 0.5. Vehicle 0 dithers 0.05..0.3 from its goal: not stuck. Vehicle 1
    oscillates 10 +- 0.1 from it: stuck. Vehicle 2 closes from 10 to 6: not stuck. Vehicle 3
    holds 1.5 from it, just beyond a step: stuck."""
    targets = np.array([[0.0, 0.0], [0.0, 5.0], [0.0, 10.0], [0.0, 15.0]])
    offsets = np.array(
        [
            [0.05, 10.0, 10.0, 1.5],
            [-0.3, 10.1, 9.0, 1.5],
            [0.2, 9.9, 8.0, 1.5],
            [-0.1, 10.1, 7.0, 1.5],
            [0.05, 9.9, 6.0, 1.5],
        ]
    )
    poses = np.stack([targets[:, 0] + offsets, np.broadcast_to(targets[:, 1], offsets.shape)], -1)
    scenario = replace(hand_scenario(poses[0], targets, NO_OBSTACLES), goal_tolerance=None)
    folder = write_log(tmp_path / "untolerant", scenario, poses)
    summary = metrics(folder, StuckRule(window=3, progress=0.5))
    vehicles = pd.read_parquet(folder / "vehicles.parquet")
    assert vehicles["stuck"].tolist() == [False, True, False, True]
    assert summary["stuck"] == 2 and summary["arrived"] == 0


def test_clearance_in_blocks_of_vehicles_equals_all_vehicles_at_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(3)
    positions, centres = rng.normal(0, 5, (23, 2)), rng.normal(0, 5, (3, 2))
    widths = rng.uniform(1, 2, 3)
    whole = (np.linalg.norm(positions[:, None] - centres, axis=-1) / widths).min(axis=-1)
    monkeypatch.setattr(vehicle_metrics, "CLEARANCE_GAPS", 7)  # two vehicles (6 gaps) a block
    np.testing.assert_array_equal(vehicle_metrics.clearance(positions, centres, widths), whole)
