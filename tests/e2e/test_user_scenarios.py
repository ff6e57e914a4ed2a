"""A user's own scenario from `--config-dir`: a copy of a shipped one, edited, runs as its own;
a typo in it names the unknown key."""

from __future__ import annotations

import re

from support.cli import PROJECT, Cli, assert_ok, output
from support.mcap_log import read_log


def test_own_scenario_from_config_dir(cli: Cli) -> None:
    """The copy starts from the same base values (the `scenario` section of conf/config.yaml);
    it changes its name and its max_steps."""
    shipped = (PROJECT / "conf" / "scenario" / "two_groups.yaml").read_text()
    mine = re.sub(r"^name: two_groups", "name: mine", shipped, flags=re.M)
    if re.search(r"^max_steps: ", mine, flags=re.M):
        mine = re.sub(r"^max_steps: \d+", "max_steps: 20", mine, flags=re.M)
    else:  # two_groups takes max_steps from conf/config.yaml's base values: set it here
        mine += "max_steps: 20\n"
    assert mine.count("mine") == 1 and "max_steps: 20" in mine
    (cli.cwd / "myconf" / "scenario").mkdir(parents=True)
    (cli.cwd / "myconf" / "scenario" / "mine.yaml").write_text(mine)

    result = cli("--config-dir", str(cli.cwd / "myconf"), "scenario=mine")
    assert_ok(result)
    assert "steps: 20 (max_steps)" in result.stdout
    log = read_log(cli.run_dir / "run.mcap")
    assert log.config["scenario"]["name"] == "mine"
    assert log.status["steps"] == 20
    assert log.config["scenario"]["safe_distance"] == 0.8  # a base value, from conf/config.yaml
    assert log.config["scenario"]["starts"] == [
        [-4.5, -12.0],
        [-1.5, -12.0],
        [1.5, -12.0],
        [4.5, -12.0],
    ]
    assert "name: mine" in (cli.run_dir / ".hydra" / "config.yaml").read_text()


def test_own_scenario_with_a_typo_names_the_key(cli: Cli) -> None:
    (cli.cwd / "myconf" / "scenario").mkdir(parents=True)
    (cli.cwd / "myconf" / "scenario" / "typo.yaml").write_text("name: typo\nn_agent: 3\n")
    result = cli("--config-dir", str(cli.cwd / "myconf"), "scenario=typo")
    assert result.returncode == 2, output(result)
    assert "Traceback" not in output(result)
    assert result.stderr.startswith("troop: error: scenario.n_agent: unknown key")
    assert result.stderr.count("\n") == 1, result.stderr
    assert not cli.run_dir.exists()


def test_a_user_scenario_with_a_shipped_name_wins(cli: Cli) -> None:
    """`--config-dir DIR` comes before the shipped configs: DIR/scenario/two_groups.yaml is the
    one `scenario=two_groups` reads (it used to be ignored silently for the shipped file)."""
    shipped = (PROJECT / "conf" / "scenario" / "two_groups.yaml").read_text()
    (cli.cwd / "myconf" / "scenario").mkdir(parents=True)
    (cli.cwd / "myconf" / "scenario" / "two_groups.yaml").write_text(shipped + "max_steps: 7\n")
    result = cli("--config-dir", str(cli.cwd / "myconf"), "scenario=two_groups")
    assert_ok(result)
    log = read_log(cli.run_dir / "run.mcap")
    assert log.config["scenario"]["name"] == "two_groups"
    assert log.config["scenario"]["max_steps"] == 7
    assert log.status["steps"] == 7
