"""Sweeps through Hydra's submitit launcher (the `slurm` extra), through the real CLI.

`hydra/launcher=submitit_local` runs the jobs as local processes exactly as submitit runs them
on Slurm (pickled, in a process of their own, submitit's signal handlers installed): the same
run.mcap bytes and aggregate as the basic launcher, a job killed with SIGTERM finished as
incomplete and redone by resume. `submitit_slurm` itself needs a cluster: here only its
refusal on a machine without Slurm and its config are tested.
"""

from __future__ import annotations

import os
import shutil
import signal
import time
from pathlib import Path

import pandas as pd
import pytest
from support.cli import Result, output, start, start_in_a_terminal, troop
from support.mcap_log import read_log

from troop.app import submitit

SEEDS = ("scenario=two_groups", "seed=0,1,2", "record.rrd=false", "scenario.max_steps=60")
TIMING = ("run", "planner_ms_per_step")  # a run's folder and its clock differ between sweeps


def sweep(cwd: Path, folder: str, *args: str) -> Result:
    return troop(cwd, "-m", *args, f"hydra.sweep.dir={cwd / folder}", timeout=300)


def job_folders(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if (p / ".hydra").is_dir())


def test_submitit_local_writes_the_basic_launchers_bytes_and_aggregate(tmp_path: Path) -> None:
    basic = sweep(tmp_path, "basic", *SEEDS)
    local = sweep(tmp_path, "local", *SEEDS, "hydra/launcher=submitit_local")
    for result in (basic, local):
        assert result.returncode == 0, output(result)
        assert "Traceback" not in output(result)
    assert "3 of 3 complete, 0 failed" in local.stdout
    pairs = zip(job_folders(tmp_path / "basic"), job_folders(tmp_path / "local"), strict=True)
    for ours, theirs in pairs:
        assert ours.name == theirs.name
        assert (ours / "run.mcap").read_bytes() == (theirs / "run.mcap").read_bytes()
    tables = [pd.read_parquet(tmp_path / name / "runs.parquet") for name in ("basic", "local")]
    pd.testing.assert_frame_equal(*(t.drop(columns=list(TIMING)) for t in tables))
    again = sweep(tmp_path, "local", *SEEDS, "hydra/launcher=submitit_local")
    assert "3 skipped: already complete" in again.stdout, output(again)


def submit_processes() -> list[int]:
    """The pids of submitit's job processes (`python -u -m submitit.core._submit FOLDER`)."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            command = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"submitit.core._submit" in command:
            found.append(int(entry.name))
    return found


def test_a_job_killed_with_sigterm_is_incomplete_and_redone_by_resume(tmp_path: Path) -> None:
    """Slurm's preemption and time limits send SIGTERM: the job's log is finished and marked
    incomplete, the launcher waits for the rest, the sweep says so (exit 1), and running the
    same command again redoes that job alone."""
    args = ("scenario=passino", "seed=0,1", "scenario.max_steps=20000", "record.rrd=false")
    folder = tmp_path / "sweep"
    head = start(tmp_path, "-m", *args, "hydra/launcher=submitit_local", sweep_dir=folder)
    deadline = time.monotonic() + 60
    while len(list(folder.glob("*/run.mcap"))) < 2 or not submit_processes():
        assert time.monotonic() < deadline, "the jobs did not start"
        time.sleep(0.2)
    time.sleep(1.0)  # both runs under way
    victim = min(submit_processes())
    os.kill(victim, signal.SIGTERM)
    stdout, stderr = head.communicate(timeout=240)
    assert head.returncode == 1, stdout + stderr
    assert "Traceback" not in stdout + stderr
    assert "1 of 2 complete, 0 failed, 1 incomplete" in stdout, stdout + stderr
    incomplete = [
        job
        for job in job_folders(folder)
        if read_log(job / "run.mcap").status["status"] != "complete"
    ]
    assert len(incomplete) == 1
    assert read_log(incomplete[0] / "run.mcap").status["reason"] == "SIGTERM"
    assert not (incomplete[0] / "run.json").exists()  # never taken for complete
    again = sweep(tmp_path, "sweep", *args, "hydra/launcher=submitit_local")
    assert again.returncode == 0, output(again)
    assert "2 of 2 complete, 0 failed, 0 incomplete" in again.stdout
    assert "1 skipped" in again.stdout
    assert read_log(incomplete[0] / "run.mcap").status["status"] == "complete"


def test_submitit_slurm_without_slurm_is_one_line_and_writes_nothing(tmp_path: Path) -> None:
    if all(shutil.which(command) for command in submitit.SLURM_COMMANDS):
        pytest.skip("this machine has Slurm")
    result = sweep(tmp_path, "slurm", "seed=0,1", "hydra/launcher=submitit_slurm")
    assert result.returncode == 2, output(result)
    lines = result.stderr.strip().splitlines()
    assert lines == [
        "troop: error: hydra/launcher=submitit_slurm: no Slurm on this machine (sbatch and srun "
        "not on PATH); submit from the cluster's login node, or run the same jobs here with "
        "hydra/launcher=submitit_local"
    ], result.stderr
    assert not (tmp_path / "slurm").exists()


@pytest.mark.parametrize(
    ("override", "words"),
    [
        ("hydra.launcher.bogus=1", ("hydra.launcher.bogus", "unknown key")),
        ("hydra.launcher.cpus_per_task=many", ("hydra.launcher.cpus_per_task", "many")),
    ],
)
def test_a_wrong_launcher_option_is_one_line(tmp_path: Path, override: str, words: tuple) -> None:
    result = sweep(tmp_path, "bad", "seed=0,1", "hydra/launcher=submitit_local", override)
    assert result.returncode == 2, output(result)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("troop: error: "), result.stderr
    assert all(word in lines[0] for word in words)
    assert not (tmp_path / "bad").exists()


def test_the_memory_request_is_troops_estimate_unless_given(tmp_path: Path) -> None:
    """mem_gb null (troop's default) is filled in from the budget; a given one is kept; troop's
    defaults (one CPU) are on the launcher the jobs see."""
    small = sweep(
        tmp_path,
        "small",
        "seed=0",
        "scenario.max_steps=3",
        "record.rrd=false",
        "hydra/launcher=submitit_local",
    )
    assert small.returncode == 0, output(small)
    launcher = (tmp_path / "small" / "multirun.yaml").read_text()
    assert "mem_gb: 1\n" in launcher and "cpus_per_task: 1\n" in launcher
    given = sweep(
        tmp_path,
        "given",
        "seed=0",
        "scenario.max_steps=3",
        "record.rrd=false",
        "hydra/launcher=submitit_local",
        "hydra.launcher.mem_gb=7",
    )
    assert given.returncode == 0, output(given)
    assert "mem_gb: 7\n" in (tmp_path / "given" / "multirun.yaml").read_text()


def terminal_output(pid: int, terminal: int, timeout: float = 120) -> str:
    """Everything the command writes on its terminal until it exits."""
    chunks = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            data = os.read(terminal, 65536)
        except OSError:  # the command has exited and closed its side
            break
        if not data:
            break
        chunks.append(data)
    os.close(terminal)
    os.waitpid(pid, 0)
    return b"".join(chunks).decode(errors="replace")


def test_a_submitit_sweep_shows_its_queue_in_a_terminal(tmp_path: Path) -> None:
    """Its jobs' own progress lines go to their submitit logs: the command shows the sweep's
    line whenever it changes, running and queued jobs apart, then the final line."""
    args = ("-m", "seed=0,1,2", "scenario.max_steps=400", "record.rrd=false")
    folder = tmp_path / "sweep"
    pid, terminal = start_in_a_terminal(
        tmp_path, *args, "hydra/launcher=submitit_local", f"hydra.sweep.dir={folder}"
    )
    shown = terminal_output(pid, terminal)
    assert "sweep: 0/3 done, 0 failed, " in shown, shown
    assert " running, " in shown and " queued" in shown
    assert "3 of 3 complete, 0 failed" in shown


def test_a_failed_job_is_recorded_and_aggregated(tmp_path: Path) -> None:
    """One job's scenario cannot be built: it fails alone (failed.json), the other completes,
    the aggregate and the sweep figure are made, and the command exits 1."""
    args = ("scenario.obstacles.count=8,60", "scenario.obstacles.gap=5", "scenario.max_steps=30")
    result = sweep(tmp_path, "sweep", *args, "record.rrd=false", "hydra/launcher=submitit_local")
    assert result.returncode == 1, output(result)
    assert "Traceback" not in output(result)
    assert "1 of 2 complete, 1 failed" in result.stdout
    assert "placed only" in result.stderr
    assert len(list((tmp_path / "sweep").glob("*/failed.json"))) == 1
    assert (tmp_path / "sweep" / "figures" / "success_by_scenario.obstacles.count.png").exists()
