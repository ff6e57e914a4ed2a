"""A run's folder: what a normal run writes and prints, the same seed giving the same bytes, and
a used run or sweep folder never being overwritten."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli, Run, assert_ok, output
from support.mcap_log import Log, read_log


def file_bytes(folder: Path) -> dict[str, bytes]:
    """Every file below `folder` (relative name -> contents)."""
    return {
        str(path.relative_to(folder)): path.read_bytes()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


# --- a normal run -----------------------------------------------------------------------------


def test_run_writes_its_folder_and_prints_a_summary(quick: Run, quick_log: Log) -> None:
    assert_ok(quick.result)
    for name in ("run.mcap", "timing.json", "run.log", ".hydra/config.yaml"):
        assert (quick.folder / name).is_file(), name

    out = quick.result.stdout
    steps = re.search(r"^steps: (\d+) \((.+)\)$", out, re.M)
    arrived = re.search(r"^arrived: (\d+) of (\d+) vehicles$", out, re.M)
    separation = re.search(r"^smallest separation: (\S+)$", out, re.M)
    assert steps and arrived and separation, out
    assert (int(steps[1]), steps[2]) == (30, "max_steps")
    assert int(arrived[2]) == 4
    assert len(re.findall(r"^  vehicle \d: ", out, re.M)) == 4
    assert steps[0] in (quick.folder / "run.log").read_text()

    # the summary agrees with the log: steps, and the smallest separation over all poses
    assert quick_log.status["steps"] == 30
    positions = quick_log.positions()
    gaps = np.linalg.norm(positions[:, :, None, :] - positions[:, None, :, :], axis=-1)
    gaps[:, np.arange(4), np.arange(4)] = np.inf
    assert float(separation[1]) == pytest.approx(gaps.min(), abs=5e-4)

    timing = json.loads((quick.folder / "timing.json").read_text())
    assert timing["steps"] == 30
    assert len(timing["planner_seconds"]) == 30
    assert all(s >= 0 for s in timing["planner_seconds"])


# --- determinism --------------------------------------------------------------------------------


def test_same_seed_same_bytes_other_seed_other_bytes(quick: Run, cli: Cli) -> None:
    assert_ok(quick.result)
    again = cli(*quick.args, run_dir=Path("again"))
    other = cli(*quick.args, "seed=4", run_dir=Path("other"))
    assert_ok(again)
    assert_ok(other)
    assert (cli.cwd / "again" / "run.mcap").read_bytes() == quick.mcap.read_bytes()
    assert (cli.cwd / "other" / "run.mcap").read_bytes() != quick.mcap.read_bytes()
    assert read_log(cli.cwd / "other" / "run.mcap").config["seed"] == 4


# --- never overwriting --------------------------------------------------------------------------


def test_a_used_run_folder_is_refused_and_left_as_it_was(cli: Cli) -> None:
    first = cli("scenario.max_steps=5")
    assert_ok(first)
    before = file_bytes(cli.run_dir)
    assert {"run.mcap", ".hydra/config.yaml", "timing.json"} <= set(before)

    second = cli("scenario.max_steps=7", "seed=9")
    assert second.returncode != 0, output(second)
    assert "Traceback" not in output(second)
    assert "already holds run.mcap" in second.stderr
    assert "hydra.run.dir" in second.stderr
    assert file_bytes(cli.run_dir) == before


def test_another_sweep_in_a_used_sweep_folder_leaves_the_first_runs_alone(cli: Cli) -> None:
    first = cli.sweep("seed=1,2", "scenario.max_steps=3")
    assert_ok(first)
    jobs = ("scenario.max_steps=3,seed=1", "scenario.max_steps=3,seed=2")
    before = {job: file_bytes(cli.sweep_dir / job) for job in jobs}
    assert all({"run.mcap", "run.json", ".hydra/config.yaml"} <= set(b) for b in before.values())

    second = cli.sweep("seed=1,2", "scenario.max_steps=4")
    assert_ok(second)
    assert {job: file_bytes(cli.sweep_dir / job) for job in jobs} == before
    assert (cli.sweep_dir / "scenario.max_steps=4,seed=2" / "run.json").exists()


def test_a_second_run_without_recordings_leaves_the_first_as_it_was(cli: Cli) -> None:
    """record=none writes no run.mcap or run.rrd to claim: its timing.json, run.json and .hydra/
    mark the folder used all the same."""
    first = cli("record=none", "scenario.max_steps=3")
    assert_ok(first)
    before = file_bytes(cli.run_dir)
    assert {"run.json", "timing.json", ".hydra/config.yaml"} <= set(before)

    second = cli("record=none", "scenario.max_steps=4")
    assert second.returncode == 2, output(second)
    assert second.stderr.startswith(f"troop: error: run folder {cli.run_dir} already holds ")
    assert second.stderr.count("\n") == 1, second.stderr
    assert file_bytes(cli.run_dir) == before


def test_a_scenario_name_never_puts_the_run_folder_elsewhere(cli: Cli) -> None:
    """The default run folder is outputs/runs/<scenario.name>/...: a name with `..` is refused
    before Hydra makes any folder, so nothing is written anywhere."""
    escaped = f"escaped-{cli.cwd.name}"
    result = cli(f"scenario.name=../../../{escaped}", "record=none", run_dir=None)
    assert result.returncode == 2, output(result)
    assert result.stderr.startswith("troop: error: scenario.name: expected a name of letters")
    assert result.stderr.count("\n") == 1, result.stderr
    assert not (cli.cwd.parent / escaped).exists()
    assert list(cli.cwd.iterdir()) == []


# --- what a run says ----------------------------------------------------------------------------


def test_a_run_prints_its_folder_and_how_to_open_its_recording(quick: Run) -> None:
    assert_ok(quick.result)
    lines = quick.result.stdout.splitlines()
    assert f"run folder: {quick.folder}" in lines
    assert f"open the recording: rerun {quick.folder / 'run.rrd'}" in lines


def test_passino_says_its_arrival_is_not_judged(passino: Run) -> None:
    """scenario=passino has no goal tolerance: no vehicle can arrive, none "did not arrive"."""
    assert_ok(passino.result)
    out = passino.result.stdout
    assert "arrived: no goal tolerance: arrival not judged" in out.splitlines()
    assert "did not arrive" not in out
    assert re.search(r"^steps: 50 \(max_steps\)$", out, re.M)
