"""`planner=khatib` end to end: the CLI's run through the `rerun` CLI's checks and every pipeline
stage that reads one run; its options given to another planner are refused in one line."""

from __future__ import annotations

import re

from support.cli import Cli, assert_ok, output, rerun
from support.mcap_log import TOPICS


def test_a_khatib_run_checks_and_goes_through_the_pipelines(cli: Cli) -> None:
    assert_ok(cli("scenario=two_groups", "planner=khatib", "seed=3"))
    check = rerun("mcap", "check", cli.run_dir / "run.mcap")
    assert check.returncode == 0, output(check)
    for topic in TOPICS:
        assert re.search(rf"^ok\s+\d+\s+\d+\s+{re.escape(topic)}\s", check.stdout, re.M), topic
    verify = rerun("rrd", "verify", cli.run_dir / "run.rrd")
    assert verify.returncode == 0, output(verify)
    read = cli.stage("read", cli.run_dir)
    assert read.returncode == 0, output(read)
    assert "complete (all arrived)" in read.stdout and "cost vectors of 4" in read.stdout
    figures = cli.stage("figures", cli.run_dir)
    assert figures.returncode == 0, output(figures)
    assert "4 figures; fig4, fig7 and fig8 skipped" in figures.stdout
    written = {path.name for path in (cli.run_dir / "figures").iterdir()}
    assert written == {"fig2_start.png", "fig3_obstacles.png", "fig6_online.png", "fig9_paths.png"}


def test_a_khatib_option_given_to_the_paper_planner_is_one_line_naming_it(cli: Cli) -> None:
    result = cli("planner.eta=1")
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "troop: error: planner.eta: unknown key (Key 'eta' not in 'ContourPlannerConfig')"
    )
    assert not cli.run_dir.exists()
