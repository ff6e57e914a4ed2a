"""Where the recording goes: the `.rrd` file and/or a live viewer (spawned or connected to)."""

from __future__ import annotations

import shutil
import socket
import sys
from pathlib import Path
from urllib.parse import urlsplit

import rerun as rr

from troop.config.schema import RecordConfig, Viewer
from troop.errors import UserError

VIEWER_PORT = 9876  # where a spawned viewer listens


def viewer_executable() -> str | None:
    """The `rerun` beside this Python when PATH has none (a venv run without activating it)."""
    if shutil.which("rerun") is not None:
        return None
    beside = Path(sys.executable).parent / "rerun"
    return str(beside) if beside.exists() else None


def viewer_answers(url: str) -> bool:
    """Whether something accepts connections at the host and port of a `rerun+http://` URL."""
    address = urlsplit(url)
    try:
        with socket.create_connection((address.hostname, address.port or 80), timeout=2.0):
            return True
    except OSError:
        return False


def sinks(
    record: RecordConfig, path: Path | None, stream: rr.RecordingStream
) -> list[rr.FileSink | rr.GrpcSink]:
    """The file and/or the live viewer the recording goes to (spawning the viewer if asked).

    Raises UserError when the live viewer cannot be reached: streaming to nobody would hold
    the end of the run for the flush timeout.
    """
    targets: list[rr.FileSink | rr.GrpcSink] = []
    if path is not None:
        targets.append(rr.FileSink(str(path)))
    if record.viewer is Viewer.spawn:
        url = f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"
        rr.spawn(
            port=VIEWER_PORT, connect=False, executable_path=viewer_executable(), recording=stream
        )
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
                "start one with `rerun`, or use record.viewer=spawn"
            )
        targets.append(rr.GrpcSink(record.viewer_url))
    if not targets:
        raise ValueError("RerunRecorder needs a path or a live viewer (record.viewer)")
    return targets
