"""The pipeline stage commands (`python -m pipelines.STAGE`) in subprocesses.

LEFTOVER for the end-to-end suite (tests/e2e/): only the subprocess/CLI tests are left here. The
in-process tests (hand-written logs, metrics of known positions, the reader against an
independent decode, bad logs, the aggregate of a mixed folder, the intervals) moved to
tests/unit/pipelines/test_stages.py.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest


@pytest.mark.parametrize("stage", ["read", "metrics", "aggregate"])
def test_stage_commands_fail_cleanly_on_a_missing_path(stage: str, tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", f"pipelines.{stage}", str(tmp_path / "nope")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert f"pipelines.{stage}: error:" in result.stderr and "nope" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_stage_commands_have_help() -> None:
    for stage in ("read", "metrics", "aggregate"):
        result = subprocess.run(
            [sys.executable, "-m", f"pipelines.{stage}", "--help"], capture_output=True, text=True
        )
        assert result.returncode == 0 and "usage:" in result.stdout
