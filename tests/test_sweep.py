"""Sweeps through the real CLI: launchers agree, failures are tabled, interrupted sweeps resume."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

QUICK = ("scenario.max_steps=40", "record.rrd=false")


def sweep(cwd: Path, *overrides: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run(
        [sys.executable, "-m", "troop.run", "-m", *overrides],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def runs_table(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "runs.csv").sort_values("run").reset_index(drop=True)


METRICS = ["seed", "planner.n_directions", "steps", "arrived", "min_separation", "contacts"]


def test_basic_and_joblib_give_the_same_runs(tmp_path: Path) -> None:
    grid = ("seed=range(0,4)", "planner.n_directions=36,72", *QUICK)
    basic = sweep(tmp_path, *grid, f"hydra.sweep.dir={tmp_path / 'basic'}")
    joblib = sweep(
        tmp_path, *grid, "hydra/launcher=joblib", f"hydra.sweep.dir={tmp_path / 'joblib'}"
    )
    assert basic.returncode == 0, basic.stderr
    assert joblib.returncode == 0, joblib.stderr
    a, b = runs_table(tmp_path / "basic"), runs_table(tmp_path / "joblib")
    assert len(a) == 8 and (a["status"] == "complete").all()
    pd.testing.assert_frame_equal(a[METRICS], b[METRICS])
    for job in (tmp_path / "basic").glob("*/run.mcap"):
        twin = tmp_path / "joblib" / job.parent.name / "run.mcap"
        assert job.read_bytes() == twin.read_bytes(), job.parent.name
    summary = pd.read_csv(tmp_path / "basic" / "summary.csv")
    assert summary["planner.n_directions"].tolist() == [36, 72]
    assert summary["runs"].tolist() == [4, 4]


def test_a_failing_job_does_not_lose_the_others(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    # gap=50 is valid config but no scenario can be built from it: it fails only at run time
    result = sweep(
        tmp_path, "seed=0,1", "scenario.obstacles.gap=2,50", *QUICK, f"hydra.sweep.dir={folder}"
    )
    assert result.returncode == 1
    assert "Traceback" not in result.stdout + result.stderr
    assert "scenario.obstacles: placed only" in result.stderr
    runs = runs_table(folder)
    assert len(runs) == 4
    failed = runs[runs["status"] == "failed"]
    assert len(failed) == 2 and failed["reason"].str.contains("scenario.obstacles").all()
    assert (runs[runs["status"] == "complete"]["scenario.obstacles.gap"] == 2).all()
    assert (folder / "summary.parquet").exists()
    again = subprocess.run(
        [sys.executable, "-m", "pipelines.aggregate", str(folder)], capture_output=True, text=True
    )
    assert again.returncode == 0 and "failed" in again.stdout


def test_an_interrupted_sweep_resumes_without_redoing_finished_runs(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    grid = (
        "seed=range(0,6)",
        "scenario.max_steps=150",
        "record.rrd=false",
        f"hydra.sweep.dir={folder}",
    )
    process = subprocess.Popen(
        [sys.executable, "-m", "troop.run", "-m", *grid],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while len(list(folder.glob("*/run.json"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    process.communicate(timeout=60)
    finished = {
        p.parent.name: p.parent.joinpath("run.mcap").read_bytes() for p in folder.glob("*/run.json")
    }
    assert 2 <= len(finished) < 6
    stamps = {name: (folder / name / "run.mcap").stat().st_mtime_ns for name in finished}

    result = sweep(tmp_path, *grid)
    assert result.returncode == 0, result.stderr
    assert len(list(folder.glob("*/run.json"))) == 6
    for name, data in finished.items():
        assert (folder / name / "run.mcap").read_bytes() == data
        assert (folder / name / "run.mcap").stat().st_mtime_ns == stamps[name]
        assert "skipped: complete" in (folder / name / "run.log").read_text()
    assert (runs_table(folder)["status"] == "complete").all()


def test_sweep_folders_are_named_by_their_overrides(tmp_path: Path) -> None:
    """Two different sweeps started together get their own folders; the same one its old one."""
    commands = [("seed=0,1", *QUICK), ("seed=0,1", "planner.n_directions=36", *QUICK)]
    processes = [
        subprocess.Popen(
            [sys.executable, "-m", "troop.run", "-m", *c],
            cwd=tmp_path,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for c in commands
    ]
    assert all(p.wait(timeout=300) == 0 for p in processes)
    folders = sorted((tmp_path / "outputs" / "multirun").iterdir())
    assert len(folders) == 2
    assert all(len(list(f.glob("*/run.json"))) == 2 for f in folders)
    again = sweep(tmp_path, *reversed(commands[0]))  # the same overrides, in another order
    assert again.returncode == 0
    assert sorted((tmp_path / "outputs" / "multirun").iterdir()) == folders
    sweep_files = [json.loads((f / "sweep.json").read_text())["jobs"] for f in folders]
    assert sweep_files == [2, 2]


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs the [ray] extra")
def test_a_small_ray_sweep_on_a_local_ray(tmp_path: Path) -> None:
    grid = ("seed=0,1", *QUICK)
    basic = sweep(tmp_path, *grid, f"hydra.sweep.dir={tmp_path / 'basic'}")
    ray = sweep(
        tmp_path,
        *grid,
        "hydra/launcher=ray",
        "+hydra.launcher.ray.init.num_cpus=2",
        "+hydra.launcher.ray.init.include_dashboard=false",
        f"hydra.sweep.dir={tmp_path / 'ray'}",
    )
    assert basic.returncode == 0, basic.stderr
    assert ray.returncode == 0, ray.stderr
    pd.testing.assert_frame_equal(
        runs_table(tmp_path / "basic")[METRICS[:1] + METRICS[2:]],
        runs_table(tmp_path / "ray")[METRICS[:1] + METRICS[2:]],
    )


def test_sweeping_a_config_group_gives_its_table_and_figure(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    result = sweep(
        tmp_path, "planner=paper,passino", "seed=0,1", *QUICK, f"hydra.sweep.dir={folder}"
    )
    assert result.returncode == 0, result.stderr
    assert "Warning" not in result.stderr
    summary = pd.read_csv(folder / "summary.csv")
    assert sorted(summary["planner"]) == ["paper", "passino"]
    assert (folder / "figures" / "success_by_planner.png").stat().st_size > 10_000


def test_a_stale_failure_is_cleared_when_the_run_is_complete(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    grid = ("seed=0", *QUICK, f"hydra.sweep.dir={folder}")
    assert sweep(tmp_path, *grid).returncode == 0
    (job,) = folder.glob("*/run.json")
    (job.parent / "failed.json").write_text('{"error": "from an earlier attempt"}')
    again = sweep(tmp_path, *grid)
    assert again.returncode == 0, again.stderr
    assert not (job.parent / "failed.json").exists()
    assert (runs_table(folder)["status"] == "complete").all()


def test_a_job_whose_outputs_went_missing_is_redone(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    grid = ("seed=0", *QUICK, f"hydra.sweep.dir={folder}")
    assert sweep(tmp_path, *grid).returncode == 0
    (job,) = folder.glob("*/run.json")
    (job.parent / "run.mcap").unlink()
    assert sweep(tmp_path, *grid).returncode == 0
    assert (job.parent / "run.mcap").exists()
    assert "redoing an incomplete run" in (job.parent / "run.log").read_text()


def test_a_job_running_in_another_process_is_left_alone(tmp_path: Path) -> None:
    import fcntl

    folder = tmp_path / "sweep"
    grid = ("seed=0,1", *QUICK, f"hydra.sweep.dir={folder}")
    job = folder / "record.rrd=False,scenario.max_steps=40,seed=0"
    job.mkdir(parents=True)
    (job / "run.mcap").write_bytes(b"being written by another process")
    with (job / ".lock").open("a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)  # as the other process's run would
        result = sweep(tmp_path, *grid)
    assert (job / "run.mcap").read_bytes() == b"being written by another process"
    assert "skipped: running in another process" in (job / "run.log").read_text()
    assert (folder / "record.rrd=False,scenario.max_steps=40,seed=1" / "run.json").exists()
    assert result.returncode == 1  # the locked job is not complete: the table says so
