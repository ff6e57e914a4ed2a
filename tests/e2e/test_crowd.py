"""scenario=crowd through the real CLI: max_steps null is derived for the run (the budget, the
progress and the log take it), the troop arrives, and the options it turns on are logged."""

from __future__ import annotations

from support.cli import Cli, assert_ok
from support.mcap_log import read_log


def test_a_small_crowd_runs_to_its_arrival_with_a_derived_max_steps(cli: Cli) -> None:
    result = cli("scenario=crowd", "scenario.layout.n_vehicles=40", "record.rrd=false")
    assert_ok(result)
    assert "arrived: 40 of 40 vehicles" in result.stdout
    log = read_log(cli.run_dir / "run.mcap")
    scenario = log.config["scenario"]
    assert scenario["max_steps"] is None
    assert scenario["safe_passes"] == 20 and scenario["core_guard"] is True
    assert scenario["layout"]["kind"] == "crossing" and scenario["layout"]["goal_spacing"] == 3.0
    assert log.status["reason"] == "all arrived"
    assert log.status["steps"] == len(log.poses) - 1
