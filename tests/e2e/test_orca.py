"""planner=orca through the real CLI: a run that completes with its decision data logged, the
same bytes from two processes, and its keys' bad values refused in one line."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli, assert_ok, output, rerun
from support.mcap_log import read_log

from troop.log_contract import LOG_FILE, METRICS_FILE

ORCA = ("scenario=two_groups", "planner=orca", "seed=3", "record.rrd=false")


def test_an_orca_run_completes_and_two_processes_write_the_same_bytes(cli: Cli) -> None:
    first, second = Path("first"), Path("second")
    for folder in (first, second):
        assert_ok(cli(*ORCA, run_dir=folder))
    logs = [cli.cwd / folder / LOG_FILE for folder in (first, second)]
    digests = {hashlib.sha256(path.read_bytes()).hexdigest() for path in logs}
    assert len(digests) == 1
    check = rerun("mcap", "check", logs[0])
    assert check.returncode == 0, output(check)
    metrics = json.loads((cli.cwd / first / METRICS_FILE).read_text())
    assert metrics["all_arrived"] is True and metrics["success"] is True
    log = read_log(logs[0])
    assert log.world["decision"] == {"kind": "velocity", "entries": ["vx", "vy"]}
    composite = log.term("composite")  # (K, m, 2) the chosen velocities
    assert composite.shape[1:] == (4, 2)
    assert np.all(log.term("obstacle") == 0)
    fastest = max(log.config["scenario"]["step_range"]) / log.world["dt"]  # lambda / dt
    assert np.linalg.norm(composite, axis=-1).max() <= fastest * (1 + 1e-6)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("planner.obstacle_sides=2", "planner.obstacle_sides"),
        ("planner.radius=0", "planner.radius"),
        ("planner.w_obstacle=1", "planner.w_obstacle"),  # a key of the contour planners only
    ],
)
def test_a_bad_orca_key_is_one_line_naming_it(cli: Cli, override: str, key: str) -> None:
    result = cli("planner=orca", override)
    assert result.returncode != 0
    lines = output(result).strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("troop: error:") and key in lines[0]
    assert "Traceback" not in output(result)
