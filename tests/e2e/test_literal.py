"""planner=paper_literal through the CLI: a full run whose log `rerun mcap check` accepts, and a
neighbour key (which the pseudo-code has not) refused in one line."""

from __future__ import annotations

import json

import numpy as np
from support.cli import Cli, assert_ok, output, rerun
from support.mcap_log import read_log


def test_a_literal_run_completes_and_its_log_checks(cli: Cli) -> None:
    assert_ok(cli("scenario=two_groups", "planner=paper_literal", "seed=3"))
    mcap = cli.run_dir / "run.mcap"
    check = rerun("mcap", "check", mcap)
    assert check.returncode == 0, output(check)
    assert "/vehicles/costs" in check.stdout
    log = read_log(mcap)
    world = log.world
    assert world["step10"] == "consecutive pairs, x_i alone"
    assert (world["shift"], world["clamp_at"], world["w_neighbour"]) == (0.2, "start", 0.0)
    assert len(world["contour_angles"]) == 72
    assert log.config["planner"]["shift"] == 0.2
    assert not np.any(log.term("neighbour"))  # no neighbour term: zeros
    summary = json.loads((cli.run_dir / "metrics.json").read_text())
    assert summary["status"] == "complete"


def test_a_neighbour_key_is_one_line_naming_it(cli: Cli) -> None:
    result = cli("planner=paper_literal", "planner.w_neighbour=1")
    assert result.returncode == 2, output(result)
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("troop: error: "), result.stderr
    assert "planner.w_neighbour" in lines[0] and "LiteralPlannerConfig" in lines[0]
    assert "Traceback" not in output(result)
    assert not cli.run_dir.exists()
