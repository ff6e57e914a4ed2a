"""The unknown, changing world in run.mcap and its results, through the real CLI: the obstacles'
poses when they move, the sensing when it is on (read back with the `mcap` reader and checked
against the logged cost vectors, recomputed here from the file alone), the metrics and figures
they add, and `stuck` without a goal tolerance."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pandas as pd
import pytest
from support.cli import Cli, assert_ok, output, rerun
from support.mcap_log import OPTIONAL_TOPICS, TOPICS, Log, log_time, read_log, stamp_ns

SENSED = ("scenario=two_groups", "seed=3", "scenario.max_steps=80", "record.rrd=false")
SENSED += ("sensing=local", "sensing.memory=none", "sensing.position_noise=0.2")


def unit(angles: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def obstacle_term(
    world: dict[str, Any], positions: np.ndarray, known: np.ndarray, estimates: np.ndarray
) -> np.ndarray:
    """(c, N) w1 M_p on the contours of the cost vehicles at (c, 2) `positions`, over the (c, n)
    `known` obstacles at their logged (c, n, 3) estimates (x, y, width)."""
    r, cutoff = world["contour_radius"], world["obstacle_cutoff"]
    points = positions[:, None, :] + r * unit(np.asarray(world["contour_angles"]))  # (c, N, 2)
    centres = np.where(known[..., None], estimates[..., :2], 0.0)
    widths = np.where(known, estimates[..., 2], 1.0)
    d2 = np.sum((points[:, :, None, :] - centres[:, None, :, :]) ** 2, axis=-1)  # (c, N, n)
    peaks = np.asarray(world["obstacle_weights"]) * np.exp(-d2 / widths[:, None, :] ** 2)
    used = known.copy()
    if cutoff is not None:  # obstacles beyond r + cutoff * v' of the vehicle are left out
        used &= np.linalg.norm(positions[:, None, :] - centres, axis=-1) < r + cutoff * widths
    peaks = np.where(used[:, None, :], peaks, 0.0)
    combined = peaks.sum(axis=-1) if world["obstacle_combine"] == "sum" else peaks.max(axis=-1)
    return world["w_obstacle"] * combined


@pytest.mark.parametrize("reach", [0.5, 3.0])
def test_the_obstacle_term_is_recomputed_from_the_logged_sensing(cli: Cli, reach: float) -> None:
    """Memory none: a cost vehicle's obstacle term is exactly 0 where no obstacle is in its
    range (M_l), and elsewhere the peaks at the logged estimates and widths. Either range
    senses obstacles at some steps only (at 0.5 the vehicles walk into cores they cannot see)."""
    assert_ok(cli(*SENSED, f"sensing.range={reach}"))
    log = read_log(cli.run_dir / "run.mcap")
    world = log.world
    assert world["sensing"] == {
        "range": reach,
        "memory": "none",
        "neighbour_range": None,
        "position_noise": 0.2,
        "widening": 2.0,
    }
    steps = log.status["steps"]
    in_range, known, estimates = log.mask("in_range"), log.mask("known"), log.estimates()
    assert in_range.shape == known.shape == (steps + 1, 4, 8)
    np.testing.assert_array_equal(known, in_range)  # memory none: what is in range now
    vehicles = np.asarray(world["cost_vehicles"])
    positions, logged = log.positions()[:-1, vehicles], log.term("obstacle")
    sensing = in_range[:-1, vehicles].any(axis=2)  # (K, c)
    assert np.all(logged[~sensing] == 0.0)
    for k, c in zip(*np.nonzero(sensing), strict=True):
        expected = obstacle_term(world, positions[k, c : c + 1], known[k, [c]], estimates[k, [c]])
        np.testing.assert_allclose(logged[k, c], expected[0], rtol=1e-5, atol=1e-6)
    assert sensing.any() and not sensing.all()
    sensed = known[:, vehicles]
    true = np.asarray(world["obstacle_centres"])
    assert np.all(np.abs(estimates[..., :2] - true)[sensed] > 0)  # noisy estimates, not truths
    assert np.all(
        estimates[..., 2][sensed] > np.broadcast_to(world["obstacle_widths"], sensed.shape)[sensed]
    )
    assert np.all(np.isnan(estimates[~sensed]))


def test_a_moving_sensed_run_logs_its_world_and_adds_metrics_and_figures(cli: Cli) -> None:
    assert_ok(cli("scenario=moving", "sensing=local", "scenario.max_steps=40", "record.rrd=false"))
    mcap = cli.run_dir / "run.mcap"
    log = read_log(mcap)
    channels = {
        c.topic: log.summary.schemas[c.schema_id].name for c in log.summary.channels.values()
    }
    assert channels == {**TOPICS, **OPTIONAL_TOPICS}
    world, steps = log.world, log.status["steps"]
    assert world["obstacle_motion"] == {
        "kind": "constant_velocity",
        "speed_range": [0.0, 0.05],
        "prediction": "last centre plus last displacement",
    }
    assert len(log.obstacle_poses) == len(log.sensing) == steps + 1
    for k, message in enumerate(log.obstacle_poses):
        assert message.log_time == log_time(k, world["dt"]) == stamp_ns(message.decoded.timestamp)
        assert message.decoded.frame_id == "world"
        for pose in message.decoded.poses:
            q = pose.orientation
            assert (pose.position.z, q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 0.0, 1.0)
    centres = log.obstacle_centres()
    assert centres.shape == (steps + 1, 8, 2)
    np.testing.assert_array_equal(centres[0], world["obstacle_centres"])
    lower, upper = np.asarray(world["workspace"])
    assert np.all((centres >= lower) & (centres <= upper))
    moved = np.linalg.norm(np.diff(centres, axis=0), axis=-1)
    assert moved.max() <= 0.05 + 1e-12 and moved.max() > 0  # at most the largest speed a step
    check = rerun("mcap", "check", mcap)
    assert check.returncode == 0, output(check)
    assert "/world/obstacle_poses" in check.stdout and "/vehicles/sensing" in check.stdout

    summary = json.loads((cli.run_dir / "metrics.json").read_text())
    first = log.mask("in_range").any(axis=1)  # (K+1, n)
    expected = [int(np.argmax(f)) if f.any() else None for f in first.T]
    assert summary["obstacle_discovery_steps"] == expected
    assert summary["obstacles_discovered"] == sum(k is not None for k in expected)
    assert summary["steps_incomplete_map"] > 0
    assert cli.stage("aggregate", cli.run_dir).returncode == 0
    runs = pd.read_parquet(cli.run_dir / "runs.parquet")
    assert json.loads(runs.loc[0, "obstacle_discovery_steps"]) == expected
    assert runs.loc[0, "steps_incomplete_map"] == summary["steps_incomplete_map"]

    figures = cli.stage("figures", cli.run_dir)
    assert figures.returncode == 0, output(figures)
    for name in ("world_tracks", "world_discovery"):
        assert (cli.run_dir / "figures" / f"{name}.png").stat().st_size > 10_000


def test_a_static_fully_known_run_has_none_of_it(quick_log: Log) -> None:
    assert not set(OPTIONAL_TOPICS) & set(quick_log.messages)
    assert not {"obstacle_motion", "sensing"} & set(quick_log.world)
    assert "sensing" not in quick_log.config


@pytest.mark.parametrize(
    ("overrides", "stuck"),
    [(("planner.obstacle_combine=sum", "planner.perturbation.enabled=false"), True), ((), False)],
    ids=["the sum trap", "the max path to the goal"],
)
def test_stuck_without_a_goal_tolerance(cli: Cli, overrides: tuple[str, ...], stuck: bool) -> None:
    """Passino's vehicle caught by the summed peaks near (17.2, 17.2) is stuck; on his max path it
    reaches the goal and dithers there for the rest of its 500 steps: not stuck."""
    assert_ok(cli("scenario=passino", *overrides, "record.rrd=false"))
    summary = json.loads((cli.run_dir / "metrics.json").read_text())
    vehicle = pd.read_parquet(cli.run_dir / "vehicles.parquet").iloc[0]
    assert summary["steps"] == 500 and summary["arrived"] == 0
    assert summary["stuck"] == int(stuck) and bool(vehicle["stuck"]) is stuck
    assert bool(vehicle["final_distance"] > 10) is stuck
