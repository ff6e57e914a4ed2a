"""Where the recording goes: the `.rrd` file and/or a live viewer (spawned or connected to)."""

from __future__ import annotations

import shutil
import socket
import sys
from pathlib import Path
from urllib.parse import urlsplit

import rerun as rr
import rerun_bindings

from troop.config.schema import RecordConfig, Viewer
from troop.errors import UserError

VIEWER_PORT = 9876  # where a spawned viewer listens
VIEWER_BIND = "127.0.0.1"  # and on which address: this machine only (`rerun` alone binds 0.0.0.0)


def viewer_executable() -> str | None:
    """The `rerun` beside this Python when PATH has none (a venv run without activating it)."""
    if shutil.which("rerun") is not None:
        return None
    beside = Path(sys.executable).parent / "rerun"
    return str(beside) if beside.exists() else None


def spawn_viewer(port: int, headless: bool = False) -> int | None:
    """Start a Rerun viewer listening on VIEWER_BIND:`port` only; its pid (None if not started).

    rr.spawn (rerun 0.41) has no bind address and its viewer listens on 0.0.0.0: this is its
    call to the bindings, with `--bind` passed to the viewer. To watch from another machine,
    start a viewer there (or `rerun --bind ADDRESS` here) and use record.viewer=connect.
    """
    return rerun_bindings.spawn(
        port=port,
        memory_limit="75%",  # rr.spawn's defaults
        server_memory_limit="1GiB",
        hide_welcome_screen=False,
        detach_process=True,
        executable_name="rerun",
        executable_path=viewer_executable(),
        extra_args=["--bind", VIEWER_BIND],
        extra_env=[("RERUN_APP_ONLY", "true")],  # as rr.spawn: an app, no analytics prompt
        headless=headless,
    )


def viewer_answers(url: str) -> bool:
    """Whether something accepts connections at the host and port of a `rerun+http://` URL."""
    address = urlsplit(url)
    try:
        with socket.create_connection((address.hostname, address.port or 80), timeout=2.0):
            return True
    except OSError:
        return False


def sinks(record: RecordConfig, path: Path | None) -> list[rr.FileSink | rr.GrpcSink]:
    """The file and/or the live viewer the recording goes to (spawning the viewer if asked).

    Raises UserError when the live viewer cannot be reached: streaming to nobody would hold
    the end of the run for the flush timeout.
    """
    targets: list[rr.FileSink | rr.GrpcSink] = []
    if path is not None:
        targets.append(rr.FileSink(str(path)))
    if record.viewer is Viewer.spawn:
        url = f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"
        spawn_viewer(VIEWER_PORT)
        if not viewer_answers(url):
            raise UserError(
                f"record.viewer=spawn: the Rerun viewer did not start on port {VIEWER_PORT} "
                "(no display?); record.viewer=connect streams to one started elsewhere"
            )
        targets.append(rr.GrpcSink(url))
    elif record.viewer is Viewer.connect:
        if not viewer_answers(record.viewer_url):
            raise UserError(
                f"record.viewer_url: no Rerun viewer answers at {record.viewer_url}; "
                "start one with `rerun --bind 127.0.0.1`, or use record.viewer=spawn"
            )
        targets.append(rr.GrpcSink(record.viewer_url))
    if not targets:
        raise ValueError("RerunRecorder needs a path or a live viewer (record.viewer)")
    return targets
