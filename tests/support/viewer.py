"""The real Rerun viewer in tests: headless (software Vulkan: mesa-vulkan-drivers), on a free
port, asked which views it drew and what they reported."""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest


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


def views_drawn_at(viewer: Any, steps: tuple[int, ...]) -> list[Any]:
    """The views at each of `steps` (asserting that none reports a problem there); those of the
    last step."""
    views: list[Any] = []
    for step in steps:
        viewer.set_time("step", sequence=step, play_state="paused")
        views = settled_views(viewer)
        problems = {v.name: v.reports for v in views if v.reports}
        assert not problems, f"at step {step}: {problems}"
    return views


@contextmanager
def headless_viewer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    """A headless viewer on a free port (its runtime files below tmp_path), quit afterwards;
    the test is skipped without a Vulkan driver (outside CI, which installs one)."""
    from rerun.experimental import ViewerClient

    from support.cli import rerun_cli

    if not vulkan_driver_installed() and os.environ.get("CI") != "true":
        pytest.skip("needs a Vulkan driver: apt-get install mesa-vulkan-drivers (CI installs it)")
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    spawned = ViewerClient.spawn(
        headless=True, port=free_port(), hide_welcome_screen=True, executable_path=rerun_cli()
    )
    with spawned as viewer:
        try:
            yield viewer
        finally:
            viewer.quit()
