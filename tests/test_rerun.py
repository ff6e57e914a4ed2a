"""run.rrd end to end: the CLI's recording beside its run.mcap, and the recording opened in the
real viewer (headless, software Vulkan: mesa-vulkan-drivers), which must draw every view of the
default blueprint without a report and take a live stream.

LEFTOVER for the end-to-end suite (tests/e2e/): only the subprocess/CLI and viewer tests are
left here. The in-process recorder tests moved to tests/unit/record/test_rerun.py.
"""

from __future__ import annotations

import dataclasses
import os
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
from support.mcap_log import read_log
from support.rrd import read_points, verify
from support.runs import Run, composed, record

from troop.config.schema import Viewer
from troop.log_contract import RECORDING_FILE
from troop.record.rerun.recorder import RerunRecorder
from troop.record.rerun.sinks import viewer_executable


def test_the_cli_writes_run_rrd_with_the_poses_of_run_mcap(tmp_path: Path) -> None:
    folder = tmp_path / "run"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "troop.run",
            "seed=3",
            "scenario.max_steps=40",
            f"hydra.run.dir={folder}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    rrd = folder / "run.rrd"
    verify(rrd)
    (store,) = rr.chunk.RrdReader(rrd).recordings()
    assert store.application_id == "troop"
    assert store.recording_id.startswith("two_groups-seed3-")
    steps, positions = read_points(rrd, "/world/vehicles", "Points2D:positions")
    logged = read_log(folder / "run.mcap").positions()
    assert steps.tolist() == list(range(len(logged))) and len(logged) == 41
    np.testing.assert_array_equal(positions, logged.astype(np.float32))


# --- the viewer ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_groups(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The paper's scenario to the end (220 steps), blocks of 7 steps."""
    config, resolved = composed("seed=3", "record.block_steps=7")
    return record(config, resolved, tmp_path_factory.mktemp("rerun"), rrd=True)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def settled_views(viewer: Any, timeout: float = 20.0) -> list[Any]:
    """The views once loading is over and they have drawn a few frames."""
    deadline = time.monotonic() + timeout
    while True:
        state = viewer.get_state()
        if state.views and not state.loading:
            break
        assert time.monotonic() < deadline, "the viewer did not finish loading"
        time.sleep(0.2)
    time.sleep(1.0)  # reports appear once a view has drawn
    views: list[Any] = viewer.get_state().views
    return views


def vulkan_driver_installed() -> bool:
    folders = (Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d"))
    return any(any(folder.glob("*.json")) for folder in folders if folder.is_dir())


def test_the_viewer_draws_every_view_without_a_problem_and_takes_a_live_stream(
    two_groups: Run, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from rerun.experimental import ViewerClient

    if not vulkan_driver_installed() and os.environ.get("CI") != "true":
        pytest.skip("needs a Vulkan driver: apt-get install mesa-vulkan-drivers (CI installs it)")

    assert two_groups.folder is not None
    path = two_groups.folder / RECORDING_FILE
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    spawned = ViewerClient.spawn(
        headless=True,
        port=free_port(),
        hide_welcome_screen=True,
        executable_path=viewer_executable(),
    )
    with spawned as viewer:
        try:
            viewer.open(str(path.resolve()))
            for step in (0, 100, two_groups.tally.steps):
                viewer.set_time("step", sequence=step, play_state="paused")
                views = settled_views(viewer)
                problems = {v.name: v.reports for v in views if v.reports}
                assert not problems, f"at step {step}: {problems}"
            names = {v.name for v in views}
            assert {"Troop on the obstacle map M_p", "Smallest separation", "Arrivals"} <= names
            assert {"goal", "obstacle", "neighbour", "composite"} <= names
            assert "Vehicle 3: chosen direction" in names
            shot = tmp_path / "shot.png"
            viewer.save_screenshot(str(shot))
            assert shot.stat().st_size > 10_000

            live, resolved = composed("scenario.max_steps=15", "record.viewer=connect")
            settings = dataclasses.replace(live.record, viewer_url=viewer.url)
            assert settings.viewer is Viewer.connect
            record(
                dataclasses.replace(live, record=settings),
                resolved,
                also=[RerunRecorder(settings, None)],
                recording_id="live-test",
            )
            deadline = time.monotonic() + 20
            while True:
                ranges = {
                    r.store_id.split(":")[-1]: {t.name: t.end for t in r.timelines}
                    for r in viewer.get_state().recordings
                }
                if ranges.get("live-test", {}).get("step") == 15:
                    break
                assert time.monotonic() < deadline, f"the live run did not arrive: {ranges}"
                time.sleep(0.2)
        finally:
            viewer.quit()
