"""Sweeps through the real CLI: the launchers agree, failures are tabled, a swept config group
gets its table and figure, SIGTERM to a joblib sweep reaches its workers."""

from __future__ import annotations

import importlib.util
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest
from support.cli import Cli, interrupt, output, rerun
from support.mcap_log import chunks_on_disk, read_log
from support.sockets import LOOPBACK, tree_listeners

QUICK = ("scenario.max_steps=40", "record.rrd=false")
METRICS = ["seed", "planner.n_directions", "steps", "arrived", "min_separation", "contacts"]


def runs_table(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "runs.csv").sort_values("run").reset_index(drop=True)


def test_basic_and_joblib_give_the_same_runs(cli: Cli) -> None:
    grid = ("seed=range(0,4)", "planner.n_directions=36,72", *QUICK)
    basic = cli.sweep(*grid, sweep_dir=Path("basic"))
    joblib = cli.sweep(*grid, "hydra/launcher=joblib", sweep_dir=Path("joblib"))
    assert basic.returncode == 0, basic.stderr
    assert joblib.returncode == 0, joblib.stderr
    a, b = runs_table(cli.cwd / "basic"), runs_table(cli.cwd / "joblib")
    assert len(a) == 8 and (a["status"] == "complete").all()
    pd.testing.assert_frame_equal(a[METRICS], b[METRICS])
    logs = sorted((cli.cwd / "basic").glob("*/run.mcap"))
    assert len(logs) == 8  # every job's log is compared
    for job in logs:
        twin = cli.cwd / "joblib" / job.parent.name / "run.mcap"
        assert job.read_bytes() == twin.read_bytes(), job.parent.name
    summary = pd.read_csv(cli.cwd / "basic" / "summary.csv")
    assert summary["planner.n_directions"].tolist() == [36, 72]
    assert summary["runs"].tolist() == [4, 4]


def test_a_failing_job_does_not_lose_the_others(cli: Cli) -> None:
    folder = cli.sweep_dir
    # gap=50 is valid config but no scenario can be built from it: it fails only at run time
    result = cli.sweep("seed=0,1", "scenario.obstacles.gap=2,50", *QUICK)
    assert result.returncode == 1
    assert "Traceback" not in result.stdout + result.stderr
    assert "scenario.obstacles: placed only" in result.stderr
    assert "2 of 4 complete, 2 failed, 0 incomplete, 0 not started" in result.stdout
    runs = runs_table(folder)
    assert len(runs) == 4
    failed = runs[runs["status"] == "failed"]
    assert len(failed) == 2 and failed["reason"].str.contains("scenario.obstacles").all()
    assert (runs[runs["status"] == "complete"]["scenario.obstacles.gap"] == 2).all()
    assert (folder / "summary.parquet").exists()
    again = cli.stage("aggregate", folder)
    assert again.returncode == 0 and "failed" in again.stdout


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs the [ray] extra")
def test_a_sweep_without_logs_is_complete_not_failed(cli: Cli) -> None:
    """record.mcap=false writes no run.mcap by request: such runs are complete, never failed,
    and stay out of the rates (status `unlogged`); a logged run beside them is summarised."""
    result = cli.sweep("seed=0", "record.mcap=true,false", *QUICK)
    assert result.returncode == 0, result.stderr
    assert "2 of 2 complete (1 without a log: record.mcap=false), 0 failed" in result.stdout
    runs = runs_table(cli.sweep_dir).set_index("record.mcap")
    assert runs.loc[False, "status"] == "unlogged" and runs.loc[True, "status"] == "complete"
    summary = pd.read_csv(cli.sweep_dir / "summary.csv").set_index("record.mcap")
    assert summary.loc[False, "unlogged"] == 1 and summary.loc[False, "complete"] == 0
    assert summary.loc[True, "complete"] == 1


def test_a_small_ray_sweep_on_a_local_ray(cli: Cli) -> None:
    """The same runs as the basic launcher, and the local Ray that troop starts (no address
    given) listens on 127.0.0.1 only: GCS, raylet, workers, agents and the dashboard."""
    grid = ("seed=0,1", *QUICK)
    basic = cli.sweep(*grid, sweep_dir=Path("basic"))
    process = cli.start(
        "-m",
        *grid,
        "hydra/launcher=ray",
        "+hydra.launcher.ray.init.num_cpus=2",
        sweep_dir=Path("ray"),
    )
    listening: set[tuple[str, int]] = set()
    deadline = time.monotonic() + 300
    while True:
        listening |= tree_listeners(process.pid)
        try:
            out, err = process.communicate(timeout=0.2)  # (keeps reading the pipes)
            break
        except subprocess.TimeoutExpired:
            assert time.monotonic() < deadline, "the Ray sweep did not end"
    assert basic.returncode == 0, basic.stderr
    assert process.returncode == 0, out + err
    assert len(listening) >= 3, listening  # Ray's servers were seen
    assert {host for host, _ in listening} <= LOOPBACK, sorted(listening)
    pd.testing.assert_frame_equal(
        runs_table(cli.cwd / "basic")[METRICS[:1] + METRICS[2:]],
        runs_table(cli.cwd / "ray")[METRICS[:1] + METRICS[2:]],
    )


def test_sweeping_a_config_group_gives_its_table_and_figure(cli: Cli) -> None:
    folder = cli.sweep_dir
    result = cli.sweep("planner=paper,passino", "seed=0,1", *QUICK)
    assert result.returncode == 0, result.stderr
    assert "Warning" not in result.stderr
    summary = pd.read_csv(folder / "summary.csv")
    assert sorted(summary["planner"]) == ["paper", "passino"]
    assert (folder / "figures" / "success_by_planner.png").stat().st_size > 10_000


def test_sigterm_to_a_joblib_sweep_finishes_its_workers_files(cli: Cli) -> None:
    """SIGTERM to the sweep's own process only (as `timeout` or Kubernetes send it): it passes the
    signal on to its two workers, which finish their run.mcap marked incomplete before the pool
    is torn down; the totals count the jobs that never started."""
    folder = cli.sweep_dir
    long = ("scenario=swarm", "scenario.layout.n_vehicles=100", "scenario.max_steps=100000")
    grid = ("seed=range(0,6)", *long, "record.rrd=false", "hydra/launcher=joblib")
    process = cli.start("-m", *grid, "hydra.launcher.n_jobs=2")
    deadline = time.monotonic() + 120
    while sum(chunks_on_disk(log) > 0 for log in folder.glob("*/run.mcap")) < 2:
        assert process.poll() is None, "the sweep ended before it was signalled"
        assert time.monotonic() < deadline, "two workers did not start writing within 120 s"
        time.sleep(0.05)
    out, err = interrupt(process, timeout=90, signum=signal.SIGTERM)

    assert process.returncode == 143, out + err
    assert "Traceback" not in out + err
    logs = sorted(folder.glob("*/run.mcap"))
    assert len(logs) == 2, logs
    for log in logs:
        status = read_log(log).status  # finished: it has its summary and status
        assert status == {**status, "status": "incomplete", "reason": "SIGTERM"}
        check = rerun("mcap", "check", log)
        assert check.returncode == 0, output(check)
    assert err.count("troop: error: interrupted (SIGTERM); ") == 2, err
    assert err.count("run.mcap is finished and marked incomplete\n") == 2, err
    assert "0 of 6 complete, 0 failed, 2 incomplete, 4 not started" in out, out
    assert "sweep interrupted (SIGTERM); run the same command again to finish it" in err, err
