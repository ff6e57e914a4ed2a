"""A sweep's folders: named after the sweep's own overrides (so the same command resumes where it
stopped, never redoing a finished job) and each job's after its overrides; a job's stale
failure, missing outputs or lock held by another process are dealt with."""

from __future__ import annotations

import fcntl
import json
import re
import time
from pathlib import Path

import pandas as pd
from support.cli import Cli, interrupt, output

QUICK = ("scenario.max_steps=40", "record.rrd=false")


def runs_table(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "runs.csv").sort_values("run").reset_index(drop=True)


def job_files(sweep: Path) -> dict[Path, bytes]:
    """The files of every job's run (its run.log, which each attempt appends to, and Hydra's
    .hydra/, which Hydra writes for every job, aside)."""
    return {p: p.read_bytes() for p in sweep.glob("*/*") if p.is_file() and p.name != "run.log"}


def test_sweep_folders_are_named_by_their_overrides(cli: Cli) -> None:
    """Two different sweeps started together get their own folders, under Hydra's default
    outputs/multirun/ (no hydra.sweep.dir), each named `<its overrides, sorted>-<8 hex digits>`;
    the same sweep, its overrides in another order and with a hydra.* override more, resumes
    in its old folder. Each job's folder is named after its overrides, sorted by key."""
    commands = [("seed=0,1", *QUICK), ("seed=0,1", "planner.n_directions=36", *QUICK)]
    processes = [cli.start("-m", *c, sweep_dir=None) for c in commands]
    for process in processes:
        out, err = process.communicate(timeout=300)
        assert process.returncode == 0, out + err
    multirun = cli.cwd / "outputs" / "multirun"
    folders = sorted(multirun.iterdir())
    assert len(folders) == 2
    assert all(len(list(f.glob("*/run.json"))) == 2 for f in folders)

    readable = [  # each command's overrides, sorted and joined
        "planner.n_directions=36_record.rrd=false_scenario.max_steps=40_seed=0,1",
        "record.rrd=false_scenario.max_steps=40_seed=0,1",
    ]
    names = [
        re.fullmatch(rf"{re.escape(r)}-([0-9a-f]{{8}})", f.name)
        for r, f in zip(readable, folders, strict=True)
    ]
    assert all(names), [f.name for f in folders]
    assert names[0][1] != names[1][1]  # another sweep, another digest
    jobs = {f.name: sorted(p.parent.name for p in f.glob("*/run.json")) for f in folders}
    assert list(jobs.values()) == [
        [
            "planner.n_directions=36,record.rrd=False,scenario.max_steps=40,seed=0",
            "planner.n_directions=36,record.rrd=False,scenario.max_steps=40,seed=1",
        ],
        [
            "record.rrd=False,scenario.max_steps=40,seed=0",
            "record.rrd=False,scenario.max_steps=40,seed=1",
        ],
    ]

    first = folders[1]  # the folder of commands[0]
    stamps = {p: p.stat().st_mtime_ns for p in first.glob("*/run.mcap")}
    assert len(stamps) == 2
    # the same overrides, in another order, and Hydra overrides that do not name the sweep (the
    # launcher among them): every job is skipped, and the sweep says so and why
    again = cli.sweep(
        *reversed(commands[0]), "hydra.job.chdir=false", "hydra/launcher=joblib", sweep_dir=None
    )
    assert again.returncode == 0, output(again)
    assert (
        f"sweep {first.relative_to(cli.cwd)}: 2 of 2 complete, 0 failed, 0 incomplete, "
        "0 not started "
        "(2 skipped: already complete from an earlier run with the same config); "
    ) in again.stdout
    assert sorted(multirun.iterdir()) == folders
    assert {p: p.stat().st_mtime_ns for p in first.glob("*/run.mcap")} == stamps  # not redone
    sweep_files = [json.loads((f / "sweep.json").read_text())["jobs"] for f in folders]
    assert sweep_files == [2, 2]


def test_an_interrupted_sweep_resumes_without_redoing_finished_runs(cli: Cli) -> None:
    folder = cli.sweep_dir
    grid = ("seed=range(0,6)", "scenario.max_steps=150", "record.rrd=false")
    process = cli.start("-m", *grid)
    deadline = time.monotonic() + 120
    while len(list(folder.glob("*/run.json"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    out, err = interrupt(process)
    finished = {
        p.parent.name: p.parent.joinpath("run.mcap").read_bytes() for p in folder.glob("*/run.json")
    }
    assert 2 <= len(finished) < 6
    # honest totals: of the sweep's 6 jobs, not of the job folders there are
    totals = re.search(r": (\d) of 6 complete, 0 failed, (\d) incomplete, (\d) not started", out)
    assert totals, out + err
    complete, incomplete, not_started = map(int, totals.groups())
    assert len(finished) <= complete <= len(finished) + 1  # one may end as the signal comes
    assert complete + incomplete + not_started == 6 and not_started >= 1, out
    assert "sweep interrupted; run the same command again" in err, err
    stamps = {name: (folder / name / "run.mcap").stat().st_mtime_ns for name in finished}

    result = cli.sweep(*grid)
    assert result.returncode == 0, result.stderr
    assert len(list(folder.glob("*/run.json"))) == 6
    for name, data in finished.items():
        assert (folder / name / "run.mcap").read_bytes() == data
        assert (folder / name / "run.mcap").stat().st_mtime_ns == stamps[name]
        assert "skipped: complete" in (folder / name / "run.log").read_text()
    assert (runs_table(folder)["status"] == "complete").all()
    assert (
        f"6 of 6 complete, 0 failed, 0 incomplete, 0 not started ({len(finished)} skipped: "
        "already complete "
    ) in result.stdout


def test_a_stale_failure_is_cleared_when_the_run_is_complete(cli: Cli) -> None:
    folder = cli.sweep_dir
    grid = ("seed=0", *QUICK)
    assert cli.sweep(*grid).returncode == 0
    (job,) = folder.glob("*/run.json")
    (job.parent / "failed.json").write_text('{"error": "from an earlier attempt"}')
    again = cli.sweep(*grid)
    assert again.returncode == 0, again.stderr
    assert not (job.parent / "failed.json").exists()
    assert (runs_table(folder)["status"] == "complete").all()


def test_a_job_whose_outputs_went_missing_is_redone(cli: Cli) -> None:
    folder = cli.sweep_dir
    grid = ("seed=0", *QUICK)
    assert cli.sweep(*grid).returncode == 0
    (job,) = folder.glob("*/run.json")
    (job.parent / "run.mcap").unlink()
    assert cli.sweep(*grid).returncode == 0
    assert (job.parent / "run.mcap").exists()
    assert "redoing an incomplete run" in (job.parent / "run.log").read_text()


def test_a_job_running_in_another_process_is_left_alone(cli: Cli) -> None:
    folder = cli.sweep_dir
    grid = ("seed=0,1", *QUICK)
    job = folder / "record.rrd=False,scenario.max_steps=40,seed=0"
    job.mkdir(parents=True)
    (job / "run.mcap").write_bytes(b"being written by another process")
    with (job / ".lock").open("a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)  # as the other process's run would
        result = cli.sweep(*grid)
    assert (job / "run.mcap").read_bytes() == b"being written by another process"
    assert "skipped: running in another process" in (job / "run.log").read_text()
    assert (folder / "record.rrd=False,scenario.max_steps=40,seed=1" / "run.json").exists()
    assert result.returncode == 1  # the locked job is not complete: the table says so


def test_a_scenario_name_never_puts_a_job_outside_its_sweep(cli: Cli) -> None:
    """A job's folder is its overrides as one path component (`/` written %2F): the jobs of a
    name with `..` fail inside the sweep folder, listed in its table, and the sweep says so."""
    escaped = f"escaped-{cli.cwd.name}"
    result = cli.sweep("seed=0,1", f"scenario.name=../../../{escaped}", *QUICK)
    assert result.returncode == 1, output(result)
    assert "Traceback" not in output(result)
    assert "scenario.name: expected a name of letters" in result.stderr
    assert not (cli.cwd.parent / escaped).exists()
    assert [p.name for p in cli.cwd.iterdir()] == ["sweep"]
    jobs = sorted(p for p in cli.sweep_dir.iterdir() if p.is_dir())
    assert [job.name for job in jobs] == [
        f"record.rrd=False,scenario.max_steps=40,scenario.name=..%2F..%2F..%2F{escaped},seed={i}"
        for i in (0, 1)
    ]
    assert all((job / "failed.json").exists() for job in jobs)
    assert (runs_table(cli.sweep_dir)["status"] == "failed").all()


def test_a_sweep_after_its_scenario_changed_leaves_the_old_runs_alone(cli: Cli) -> None:
    """Sweeping `scenario=two_groups,mine`, then editing mine.yaml: the same command makes a
    new folder (the folder's digest covers what the sweep composes, each swept scenario
    included); the old folder named by hydra.sweep.dir is refused in one line; a job folder
    holding another config's run is never marked failed."""
    (cli.cwd / "myconf" / "scenario").mkdir(parents=True)
    mine = cli.cwd / "myconf" / "scenario" / "mine.yaml"
    mine.write_text("defaults: [two_groups, _self_]\nname: mine\nsafe_distance: 0.8\n")
    grid = ("--config-dir", str(cli.cwd / "myconf"), "scenario=two_groups,mine", *QUICK)
    assert cli.sweep(*grid, sweep_dir=None).returncode == 0
    (old,) = (cli.cwd / "outputs" / "multirun").iterdir()
    before = job_files(old)

    mine.write_text(mine.read_text().replace("safe_distance: 0.8", "safe_distance: 0.6"))
    changed = cli.sweep(*grid, sweep_dir=None)
    assert changed.returncode == 0, output(changed)
    assert "skipped" not in changed.stdout
    new = next(f for f in (cli.cwd / "outputs" / "multirun").iterdir() if f != old)
    assert old.name.rsplit("-", 1)[0] == new.name.rsplit("-", 1)[0]  # the same overrides
    assert (runs_table(new)["status"] == "complete").all()

    named = f"hydra.sweep.dir='{old.relative_to(cli.cwd)}'"  # quoted: the name holds = and ,
    into_old = cli.sweep(*grid, named, sweep_dir=None)
    assert into_old.returncode == 2, output(into_old)
    assert into_old.stderr.startswith(
        f"troop: error: sweep folder {old.relative_to(cli.cwd)} holds"
    )
    assert "choose another hydra.sweep.dir" in into_old.stderr
    assert into_old.stderr.count("\n") == 1, into_old.stderr

    # a sweep.json that records nothing of what it composed (an earlier troop's): the job of
    # the edited scenario finds a run of another config, says so, and leaves it as it is
    about = json.loads((old / "sweep.json").read_text())
    (old / "sweep.json").write_text(json.dumps({k: v for k, v in about.items() if k != "composed"}))
    jobwise = cli.sweep(*grid, named, sweep_dir=None)
    assert "holds a complete run of another config" in jobwise.stderr, output(jobwise)
    assert not list(old.glob("*/failed.json"))
    assert job_files(old) == before
    assert (runs_table(old)["status"] == "complete").all()
