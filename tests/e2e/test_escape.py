"""Escape from local minima through the real CLI: Passino's `sum` trap freed by either strategy
(and its log saying how), and strategy none leaving the golden bytes as they were."""

from __future__ import annotations

import hashlib

import pandas as pd
import pytest
from support.cli import Cli, assert_ok
from support.mcap_log import read_log

from e2e.test_golden_logs import GOLDEN
from troop.log_contract import LOG_FILE

SUM_TRAP = ("scenario=passino", "planner.obstacle_combine=sum", "record.rrd=false")


@pytest.mark.parametrize("strategy", ["virtual_obstacle", "random_walk"])
def test_passinos_sum_trap_is_escaped(cli: Cli, strategy: str) -> None:
    """Without escape the vehicle stays near (17.2, 17.2), over 10 from its goal
    (test_world_log.py); with either strategy it ends Passino's 500 steps (seed 0) within 1.0
    of (25, 25). The log's config and troop.world name the strategy."""
    assert_ok(cli(*SUM_TRAP, f"planner/escape={strategy}"))
    vehicle = pd.read_parquet(cli.run_dir / "vehicles.parquet").iloc[0]
    assert vehicle["final_distance"] < 1.0
    log = read_log(cli.run_dir / LOG_FILE)
    assert log.config["planner"]["escape"]["strategy"] == strategy
    assert log.world["escape"]["strategy"] == strategy


def test_strategy_none_keeps_the_golden_bytes_whatever_its_values(cli: Cli) -> None:
    """With strategy none the escape values are neither used nor logged."""
    overrides, sha256 = GOLDEN["passino deterministic"]
    assert_ok(cli(*overrides, "planner/escape=none", "planner.escape.window=7"))
    assert hashlib.sha256((cli.run_dir / LOG_FILE).read_bytes()).hexdigest() == sha256
