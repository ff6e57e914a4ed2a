"""scenario=aerial's run.rrd through the real CLI: a valid recording whose 3-D view holds the
poses of its run.mcap (its top view their x-y), and which the real viewer (headless, software
Vulkan) draws, the 3-D view beside the top view, without a report."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.cli import Run, assert_ok, troop
from support.rrd import read, read_points, verify
from support.viewer import headless_viewer, views_drawn_at

# the metrics stage is not what this checks (and reads the log only): off
AERIAL = ("scenario=aerial", "seed=1", "scenario.max_steps=40", "record.metrics=false")
MOVING = "scenario.obstacles.motion=constant_velocity"


def cli_run(tmp_path_factory: pytest.TempPathFactory, name: str, *args: str) -> Run:
    cwd = tmp_path_factory.mktemp(name)
    run = Run(args, troop(cwd, *args, run_dir=cwd / "run"), cwd / "run")
    assert_ok(run.result)
    return run


@pytest.fixture(scope="module")
def aerial(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return cli_run(tmp_path_factory, "aerial", *AERIAL)


@pytest.fixture(scope="module")
def moving(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return cli_run(tmp_path_factory, "moving", *AERIAL, MOVING)


def test_an_aerial_run_rrd_verifies_and_holds_the_3d_poses_of_its_mcap(aerial: Run) -> None:
    rrd = aerial.folder / "run.rrd"
    verify(rrd)
    assert "Warning" not in aerial.result.stderr and "Dropping" not in aerial.result.stderr
    logged = np.array(
        [
            [(p.position.x, p.position.y, p.position.z) for p in message.decoded.poses]
            for message in aerial.log().poses
        ],
        dtype=np.float32,
    )  # (K+1, m, 3)
    assert logged.shape == (41, 4, 3) and np.ptp(logged[..., 2]) > 0  # the troop climbs
    steps, rows = read(rrd, "/space/vehicles", "Points3D:positions")
    assert steps.tolist() == list(range(41))
    np.testing.assert_array_equal(np.array([row.as_py() for row in rows], np.float32), logged)
    _, top = read_points(rrd, "/world/vehicles", "Points2D:positions")
    np.testing.assert_array_equal(top, logged[..., :2])


def test_moving_obstacles_of_an_aerial_run_verify(moving: Run) -> None:
    rrd = moving.folder / "run.rrd"
    verify(rrd)
    steps, _ = read(rrd, "/space/obstacles/width", "Ellipsoids3D:centers")
    assert steps.tolist() == list(range(41))


@pytest.mark.parametrize("which", ["aerial", "moving"])
def test_the_viewer_draws_the_3d_view_beside_the_top_view_without_a_problem(
    which: str, request: pytest.FixtureRequest, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    run: Run = request.getfixturevalue(which)
    with headless_viewer(tmp_path, monkeypatch) as viewer:
        viewer.open(str((run.folder / "run.rrd").resolve()))
        views = views_drawn_at(viewer, (0, 20, 40))
        names = {v.name for v in views}
        assert {"Troop in 3-D", "Top view (x-y) on the slice of M_p at z = 8"} <= names
        shot = tmp_path / "shot.png"
        viewer.save_screenshot(str(shot))
        assert shot.stat().st_size > 10_000
