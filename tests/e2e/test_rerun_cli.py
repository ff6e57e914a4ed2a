"""Rerun end to end: the `rerun` CLI checks and converts run.mcap; the CLI's run.rrd holds the
poses of its run.mcap; and the real viewer (headless, software Vulkan: mesa-vulkan-drivers)
draws every view of the default blueprint without a report and takes a live stream."""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from support.cli import Cli, Run, assert_ok, output, rerun, troop
from support.mcap_log import TOPICS, read_log
from support.rrd import read_points
from support.sockets import listeners_on, owners
from support.viewer import free_port, headless_viewer, views_drawn_at, vulkan_driver_installed


def recording_id(rrd: Path) -> str:
    (store,) = rr.chunk.RrdReader(rrd).recordings()
    return str(store.recording_id)


# --- the rerun CLI on run.mcap ------------------------------------------------------------------


def test_rerun_checks_and_converts_the_mcap(quick: Run, tmp_path: Path) -> None:
    assert_ok(quick.result)
    check = rerun("mcap", "check", quick.mcap)
    assert check.returncode == 0, output(check)
    for topic in TOPICS:
        assert re.search(rf"^ok\s+\d+\s+\d+\s+{re.escape(topic)}\s", check.stdout, re.M), topic

    rrd = tmp_path / "run.rrd"
    convert = rerun("mcap", "convert", quick.mcap, "-o", rrd)
    assert convert.returncode == 0, output(convert)
    assert rrd.stat().st_size > 0
    verify = rerun("rrd", "verify", rrd)
    assert verify.returncode == 0, output(verify)


# --- the CLI's run.rrd --------------------------------------------------------------------------


def test_the_cli_writes_run_rrd_with_the_poses_of_run_mcap(cli: Cli) -> None:
    done = cli("seed=3", "scenario.max_steps=40")
    assert done.returncode == 0, done.stderr
    rrd = cli.run_dir / "run.rrd"
    verify = rerun("rrd", "verify", rrd)
    assert verify.returncode == 0, output(verify)
    (store,) = rr.chunk.RrdReader(rrd).recordings()
    assert store.application_id == "troop"
    assert store.recording_id.startswith("two_groups-seed3-")
    steps, positions = read_points(rrd, "/world/vehicles", "Points2D:positions")
    logged = read_log(cli.run_dir / "run.mcap").positions()
    assert steps.tolist() == list(range(len(logged))) and len(logged) == 41
    np.testing.assert_array_equal(positions, logged.astype(np.float32))


# --- the viewer ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_groups(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The paper's scenario to the end (220 steps) by the CLI, run.rrd in blocks of 7 steps."""
    cwd = tmp_path_factory.mktemp("viewer")
    args = ("seed=3", "record.block_steps=7")
    run = Run(args, troop(cwd, *args, run_dir=cwd / "run"), cwd / "run")
    assert_ok(run.result)
    return run


def test_the_viewer_draws_every_view_without_a_problem_and_takes_a_live_stream(
    two_groups: Run, cli: Cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = two_groups.folder / "run.rrd"
    steps = two_groups.log().status["steps"]
    with headless_viewer(tmp_path, monkeypatch) as viewer:
        viewer.open(str(path.resolve()))
        views = views_drawn_at(viewer, (0, 100, steps))
        names = {v.name for v in views}
        assert {"Troop on the obstacle map M_p", "Smallest separation", "Arrivals"} <= names
        assert {"goal", "obstacle", "neighbour", "composite"} <= names
        assert "Vehicle 3: chosen direction" in names
        shot = tmp_path / "shot.png"
        viewer.save_screenshot(str(shot))
        assert shot.stat().st_size > 10_000

        # a second run of the CLI streams live to this viewer (and keeps its files)
        live = cli(
            "seed=5",
            "scenario.max_steps=15",
            "record.viewer=connect",
            f"record.viewer_url='{viewer.url}'",
        )
        assert_ok(live)
        assert read_log(cli.run_dir / "run.mcap").config["record"]["viewer"] == "connect"
        live_id = recording_id(cli.run_dir / "run.rrd")
        assert live_id != recording_id(path)
        deadline = time.monotonic() + 20
        while True:
            ranges = {
                r.store_id.split(":")[-1]: {t.name: t.end for t in r.timelines}
                for r in viewer.get_state().recordings
            }
            if ranges.get(live_id, {}).get("step") == 15:
                break
            assert time.monotonic() < deadline, f"the live run did not arrive: {ranges}"
            time.sleep(0.2)


def test_the_viewer_draws_the_known_map_and_moving_obstacles_without_a_problem(
    cli: Cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """scenario=unknown with moving obstacles: both map views side by side, every view drawn
    without a report at the first, a middle and the last step."""
    moving = "scenario.obstacles.motion=constant_velocity"
    assert_ok(cli("scenario=unknown", moving, "seed=3", "scenario.max_steps=40"))
    with headless_viewer(tmp_path, monkeypatch) as viewer:
        viewer.open(str((cli.run_dir / "run.rrd").resolve()))
        views = views_drawn_at(viewer, (0, 20, 40))
        names = {v.name for v in views}
        assert "Troop on the obstacle map M_p" in names
        assert "What the troop knows: M_p of the sensed obstacles" in names


def test_a_spawned_viewer_listens_on_this_machine_only(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """record.viewer=spawn (record=live) starts the viewer bound to 127.0.0.1, not 0.0.0.0 (the
    `rerun` default). Headless here (no display): the spawn is otherwise the run's own."""
    import rerun_bindings

    from troop.app.configs import compose_config
    from troop.config.schema import Viewer
    from troop.record.rerun import sinks

    if not vulkan_driver_installed() and os.environ.get("CI") != "true":
        pytest.skip("needs a Vulkan driver: apt-get install mesa-vulkan-drivers (CI installs it)")
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    port = free_port()
    monkeypatch.setattr(sinks, "VIEWER_PORT", port)
    spawn = rerun_bindings.spawn
    monkeypatch.setattr(rerun_bindings, "spawn", lambda **kw: spawn(**{**kw, "headless": True}))
    record = compose_config("record=live").record
    assert record.viewer is Viewer.spawn
    try:
        assert len(sinks.sinks(record, None)) == 1  # the stream to the viewer
        assert listeners_on(port) == {"127.0.0.1"}
    finally:
        for pid in owners(port):  # the viewer this test spawned (detached, like the run's)
            os.kill(pid, signal.SIGTERM)
