"""`python -m pipelines.compare` on a tiny real sweep of two planners and two sensing choices."""

from __future__ import annotations

import pandas as pd
from support.cli import Cli, assert_ok


def test_compare_a_small_sweep_of_planners_and_sensing(cli: Cli) -> None:
    folder = cli.sweep_dir
    grid = ("planner=paper,passino", "sensing=full,local", "seed=0", "scenario.max_steps=30")
    assert_ok(cli.sweep(*grid, "record.rrd=false"))
    result = cli.stage("compare", folder)
    assert_ok(result)
    out = folder / "compare"
    assert result.stdout.splitlines() == [
        "4 runs: 4 complete, 1 scenario",
        f"  two_groups: {out / 'two_groups.md'}",
    ]
    table = pd.read_csv(out / "two_groups.csv")
    assert table[["planner", "sensing", "runs", "complete"]].to_numpy().tolist() == [
        ["paper", "full", 1, 1],
        ["paper", "local", 1, 1],
        ["passino", "full", 1, 1],
        ["passino", "local", 1, 1],
    ]
    runs = pd.read_csv(folder / "runs.csv")  # the sweep's own aggregate: the same runs
    assert sorted(runs["choices.sensing"]) == ["full", "full", "local", "local"]
    assert (table["min_separation_mean"] > 0).all()
    text = (out / "two_groups.md").read_text()
    assert (
        "| planner | sensing | runs | complete |" in text and "| passino | local | 1 | 1 |" in text
    )
    assert (out / "two_groups.png").stat().st_size > 10_000
    pd.testing.assert_frame_equal(pd.read_parquet(out / "two_groups.parquet"), table)
