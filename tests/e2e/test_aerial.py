"""scenario=aerial (3-D) through the real CLI: the log `rerun mcap check` accepts, its poses carry
z and a full quaternion, its world says it is 3-D, and it is the run the core computes."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
from support.cli import Run, assert_ok, output, rerun, troop
from support.mcap_log import Log

from troop.app.configs import compose_config
from troop.core.judge import judge, trajectory
from troop.core.space import contour_directions

AERIAL = ("scenario=aerial", "seed=2")


@pytest.fixture(scope="module")
def aerial(tmp_path_factory: pytest.TempPathFactory) -> Run:
    cwd = tmp_path_factory.mktemp("aerial")
    return Run(AERIAL, troop(cwd, *AERIAL, run_dir=cwd / "run"), cwd / "run")


@pytest.fixture(scope="module")
def aerial_log(aerial: Run) -> Log:
    assert_ok(aerial.result)
    return aerial.log()


def rotated_x(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (x, y, z, w) -> (..., 3) the images of +x."""
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], -1)


def test_an_aerial_log_checks_and_says_it_is_3d(aerial: Run, aerial_log: Log) -> None:
    check = rerun("mcap", "check", aerial.mcap)
    assert check.returncode == 0, output(check)
    world = aerial_log.world
    assert world["dimensions"] == 3
    assert world["obstacle_map_height"] == 8.0  # the middle of z in [0, 16]
    assert len(world["workspace"][0]) == 3 and len(world["obstacle_centres"][0]) == 3
    np.testing.assert_array_equal(world["contour_directions"], contour_directions(72, 3))
    assert "contour_angles" not in world
    assert aerial_log.config["scenario"]["dimensions"] == 3
    grid = aerial_log.messages["/world/obstacle_map"][0].decoded
    assert grid.pose.position.z == 8.0
    spheres = aerial_log.messages["/world/obstacles"][0].decoded.entities[0].spheres
    assert len(spheres) == 2  # the width's ball and the core's


def test_its_poses_carry_z_and_turn_x_onto_the_heading(aerial_log: Log) -> None:
    points, q = aerial_log.points(), aerial_log.quaternions()
    np.testing.assert_array_equal(points[0, :, 2], [4.0, 4.0, 12.0, 12.0])
    assert np.ptp(points[:, :, 2]) > 1.0  # they climb and descend
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    targets = np.array(aerial_log.world["vehicle_target"])
    first = (targets - points[0]) / np.linalg.norm(targets - points[0], axis=1, keepdims=True)
    np.testing.assert_allclose(rotated_x(q[0]), first, atol=1e-12)  # toward the goal at k = 0
    step = np.diff(points, axis=0)[:, 0]  # vehicle 0 moves roughly along its logged heading
    heading = rotated_x(q[1:, 0])
    moving = np.linalg.norm(step, axis=1) > 0
    cosine = np.einsum("kd,kd->k", step[moving], heading[moving]) / np.linalg.norm(
        step[moving], axis=1
    )
    assert np.median(cosine) > 0.9


def test_the_log_and_its_metrics_are_the_run_the_core_computes(
    aerial: Run, aerial_log: Log
) -> None:
    """The logged poses are the core's trajectory bit for bit; the metrics stage (reading only
    the log) judges it as the core's judge does, in 3-D distances."""
    scenario, positions, tally = trajectory(compose_config(*AERIAL), 2)
    np.testing.assert_array_equal(aerial_log.points(), positions)
    assert aerial_log.status["steps"] == tally.steps
    verdict = judge(scenario, positions, tally.arrival_step)
    metrics = json.loads((aerial.folder / "metrics.json").read_text())
    assert metrics["status"] == "complete" and metrics["success"] == verdict.success
    assert metrics["min_separation"] == pytest.approx(verdict.min_separation, abs=1e-12)
    assert metrics["contacts"] == verdict.contacts
    assert metrics["steps_in_core"] == verdict.core_entries
    assert metrics["min_clearance"] == pytest.approx(verdict.min_core_clearance, rel=1e-12)
    assert metrics["mean_path_ratio"] == pytest.approx(verdict.mean_path_ratio, rel=1e-9)


def test_an_aerial_run_is_deterministic(aerial: Run, tmp_path) -> None:
    again = troop(tmp_path, *AERIAL, run_dir=tmp_path / "again")
    assert_ok(again)
    digest = [
        hashlib.sha256(p.read_bytes()).hexdigest()
        for p in (aerial.mcap, tmp_path / "again" / "run.mcap")
    ]
    assert digest[0] == digest[1]
