"""Bad input at the edges of the corpus (test_bad_input_corpus): the largest seed runs through
every stage, a listed vehicle must exist, integer coordinates are numbers."""

from __future__ import annotations

import pandas as pd
from support.cli import Cli, assert_ok, output
from support.mcap_log import read_log

SEED_LIMIT = 2**63 - 1  # the largest seed: an int64 in the aggregate's tables


def test_the_largest_seed_runs_and_is_aggregated(cli: Cli) -> None:
    """seed=2**70 used to be accepted and then break the aggregate: seeds stop at 2**63 - 1
    (the corpus refuses 2**63 and 2**70), and that one goes through every stage."""
    result = cli(f"seed={SEED_LIMIT}", "scenario.max_steps=3", "record.rrd=false")
    assert_ok(result)
    aggregated = cli.stage("aggregate", cli.run_dir, "--out", cli.cwd)
    assert aggregated.returncode == 0, output(aggregated)
    runs = pd.read_parquet(cli.cwd / "runs.parquet")
    assert runs["seed"].tolist() == [SEED_LIMIT]
    assert (runs["status"] == "complete").all()


def test_a_listed_vehicle_that_does_not_exist_is_refused(cli: Cli) -> None:
    result = cli("record.costs.vehicles=listed", "record.costs.listed=[1,4]")
    assert result.returncode == 2
    assert "record.costs.listed[1]: expected a vehicle index below 4, got 4" in result.stderr
    assert "Traceback" not in output(result)
    assert not (cli.run_dir / "run.mcap").exists()


def test_integer_coordinates_are_accepted(cli: Cli) -> None:
    """`[[-4, -12], ...]` means the same as `[[-4.0, -12.0], ...]` (as for step_range=[0,1])."""
    result = cli("scenario.starts=[[-4,-12],[-1,-12],[1,-12],[4,-12]]", "scenario.max_steps=5")
    assert_ok(result)
    assert read_log(cli.run_dir / "run.mcap").positions()[0].tolist() == [
        [-4.0, -12.0],
        [-1.0, -12.0],
        [1.0, -12.0],
        [4.0, -12.0],
    ]
