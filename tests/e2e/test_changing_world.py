"""The unknown, changing world through the real CLI: every option on gives the same bytes twice;
options that are off leave the log as it was (not even their config keys are logged)."""

from __future__ import annotations

from pathlib import Path

from support.cli import Cli, assert_ok
from support.mcap_log import read_log

from troop.log_contract import LOG_FILE

EVERYTHING_ON = (
    "scenario=moving",
    "seed=5",
    "scenario.max_steps=60",
    "scenario.obstacles.motion=random_walk",
    "sensing.range=5",
    "sensing.memory=own",
    "sensing.position_noise=0.2",
    "sensing.neighbour_range=6",
    "record.rrd=false",
)


def test_every_option_on_gives_the_same_log_twice(cli: Cli) -> None:
    first, second = Path("first"), Path("second")
    assert_ok(cli(*EVERYTHING_ON, run_dir=first))
    assert_ok(cli(*EVERYTHING_ON, run_dir=second))
    data = (cli.cwd / first / LOG_FILE).read_bytes()
    assert data == (cli.cwd / second / LOG_FILE).read_bytes()
    config = read_log(cli.cwd / first / LOG_FILE).config
    assert config["sensing"]["position_noise"] == 0.2
    assert config["scenario"]["obstacles"]["motion"] == "random_walk"


def test_options_that_are_off_are_not_logged(cli: Cli) -> None:
    assert_ok(cli("scenario=two_groups", "seed=3", "scenario.max_steps=5", "record.rrd=false"))
    config = read_log(cli.run_dir / LOG_FILE).config
    assert "sensing" not in config
    assert "motion" not in config["scenario"]["obstacles"]
    assert "speed_range" not in config["scenario"]["obstacles"]
    assert "sensing" in (cli.run_dir / ".hydra" / "config.yaml").read_text()
