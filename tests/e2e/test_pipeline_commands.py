"""The pipeline stage commands (`python -m pipelines.STAGE`): help, and one clear error for a
path that does not exist, with nothing written (the cwd included)."""

from __future__ import annotations

import pytest
from support.cli import Cli

STAGES = ("read", "metrics", "aggregate", "recover", "compare")


@pytest.mark.parametrize("stage", STAGES)
def test_stage_commands_fail_cleanly_on_a_missing_path(stage: str, cli: Cli) -> None:
    result = cli.stage(stage, cli.cwd / "nope")
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert f"pipelines.{stage}: error:" in result.stderr and "nope" in result.stderr
    assert list(cli.cwd.iterdir()) == []


def test_stage_commands_have_help(cli: Cli) -> None:
    for stage in STAGES:
        result = cli.stage(stage, "--help")
        assert result.returncode == 0 and "usage:" in result.stdout
