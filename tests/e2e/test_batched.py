"""hydra/launcher=batched through the real CLI: a sweep's seeds run as one batch, every job's
folder as the basic launcher writes it (run.mcap byte for byte), resumed and failed alike."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import yaml
from support.cli import Cli

BATCHED = "hydra/launcher=batched"
SAME = ("run.mcap", "run.log", ".hydra/config.yaml", ".hydra/overrides.yaml", "vehicles.csv")
METRICS = ["seed", "steps", "arrived", "min_separation", "contacts"]
TIMED = ("planner_ms_per_step", "run", "wall_seconds")  # metrics.json keys that time or place


def jobs(folder: Path) -> list[Path]:
    return sorted(p.parent for p in folder.glob("*/.hydra"))


def hydra_section(job: Path) -> dict[str, Any]:
    """A job's .hydra/hydra.yaml without what names its launcher and its sweep folder."""
    hydra = yaml.safe_load((job / ".hydra" / "hydra.yaml").read_text())["hydra"]
    hydra.pop("launcher"), hydra.pop("sweep"), hydra["runtime"].pop("output_dir")
    hydra["runtime"]["choices"].pop("hydra/launcher")
    own = ("hydra/launcher", "hydra.sweep.dir")
    hydra["overrides"]["hydra"] = [o for o in hydra["overrides"]["hydra"] if not o.startswith(own)]
    return hydra


def metrics(job: Path) -> dict[str, object]:
    values = json.loads((job / "metrics.json").read_text())
    values["inputs"].pop("timing.json")  # its digest: the timing differs
    return {k: v for k, v in values.items() if k not in TIMED}


@pytest.mark.parametrize(
    "grid",
    [
        ("scenario=two_groups", "seed=0,1,2", "scenario.max_steps=60"),
        ("scenario=open_field", "seed=0,1", "scenario.max_steps=40"),
        ("scenario=passino", "seed=0,1", "scenario.max_steps=30"),  # one vehicle: run alone
    ],
)
def test_batched_jobs_are_the_runs_alone(cli: Cli, grid: tuple[str, ...]) -> None:
    grid += ("record.rrd=false",)
    basic = cli.sweep(*grid, sweep_dir=Path("basic"))
    batched = cli.sweep(*grid, BATCHED, sweep_dir=Path("batched"))
    assert basic.returncode == 0, basic.stderr
    assert batched.returncode == 0, batched.stderr
    alone, together = jobs(cli.cwd / "basic"), jobs(cli.cwd / "batched")
    assert [j.name for j in alone] == [j.name for j in together]
    assert len(alone) == len(grid[1].split(","))
    for a, b in zip(alone, together, strict=True):
        for name in SAME:
            assert (a / name).read_bytes() == (b / name).read_bytes(), (a.name, name)
        assert hydra_section(a) == hydra_section(b), a.name
        assert metrics(a) == metrics(b), a.name
    table = [pd.read_csv(cli.cwd / f / "runs.csv").sort_values("run") for f in ("basic", "batched")]
    pd.testing.assert_frame_equal(
        table[0][METRICS].reset_index(drop=True), table[1][METRICS].reset_index(drop=True)
    )


@pytest.mark.parametrize(
    "why",
    [
        "+hydra.callbacks.watch._target_=hydra.experimental.callbacks.LogJobReturnCallback",
        "scenario.name=tg_${seed}",  # an interpolation: each job's config composed
    ],
)
def test_jobs_the_template_cannot_start_are_composed_and_still_the_runs_alone(
    cli: Cli, why: str
) -> None:
    """A callback that watches jobs, or an interpolation in the task's config: every job's
    config is derived by Hydra's objects (troop.app.batched.start_composed), the same files."""
    grid = ("scenario=two_groups", "seed=0,1", "scenario.max_steps=40", "record.rrd=false", why)
    basic = cli.sweep(*grid, sweep_dir=Path("basic"))
    batched = cli.sweep(*grid, BATCHED, sweep_dir=Path("batched"))
    assert basic.returncode == 0 and batched.returncode == 0, basic.stderr + batched.stderr
    alone, together = jobs(cli.cwd / "basic"), jobs(cli.cwd / "batched")
    assert len(alone) == 2 and [j.name for j in alone] == [j.name for j in together]
    for a, b in zip(alone, together, strict=True):
        for name in SAME:
            assert (a / name).read_bytes() == (b / name).read_bytes(), (a.name, name)
        assert hydra_section(a) == hydra_section(b), a.name
    if why.startswith("+hydra.callbacks"):
        assert "Succeeded with return value: None" in (together[0] / "run.log").read_text()


def test_batched_jobs_without_a_log_are_the_runs_alone(cli: Cli) -> None:
    """record=none: the worlds are tallied over the batch (no per-world records): the same
    outcome lines, steps and .hydra/ as each run alone."""
    grid = ("scenario=two_groups", "seed=0,1,2", "scenario.max_steps=80", "record=none")
    basic = cli.sweep(*grid, sweep_dir=Path("basic"))
    batched = cli.sweep(*grid, BATCHED, sweep_dir=Path("batched"))
    assert basic.returncode == 0 and batched.returncode == 0, basic.stderr + batched.stderr
    assert "3 of 3 complete (3 without a log" in batched.stdout
    alone, together = jobs(cli.cwd / "basic"), jobs(cli.cwd / "batched")
    assert len(alone) == 3 and [j.name for j in alone] == [j.name for j in together]
    for a, b in zip(alone, together, strict=True):
        for name in ("run.log", ".hydra/config.yaml", ".hydra/overrides.yaml"):
            assert (a / name).read_bytes() == (b / name).read_bytes(), (a.name, name)
        assert hydra_section(a) == hydra_section(b), a.name
        timing = [json.loads((j / "timing.json").read_text()) for j in (a, b)]
        assert timing[0]["steps"] == timing[1]["steps"] > 0
        assert len(timing[1]["planner_seconds"]) == timing[1]["steps"]
        assert not (b / "run.mcap").exists()


def test_a_batched_sweep_resumes_and_redoes_only_what_is_incomplete(cli: Cli) -> None:
    grid = ("seed=0,1,2", "scenario.max_steps=30", BATCHED)  # the default recording: rrd too
    first = cli.sweep(*grid)
    assert first.returncode == 0, first.stderr
    logs = {job.name: (job / "run.mcap").read_bytes() for job in jobs(cli.sweep_dir)}
    assert all((job / "run.rrd").stat().st_size > 0 for job in jobs(cli.sweep_dir))
    redo = next(job for job in jobs(cli.sweep_dir) if job.name.endswith("seed=1"))
    (redo / "run.json").unlink()
    again = cli.sweep(*grid)
    assert again.returncode == 0, again.stderr
    assert "3 of 3 complete" in again.stdout and "(2 skipped: already complete" in again.stdout
    assert "redoing an incomplete run" in (redo / "run.log").read_text()
    assert {job.name: (job / "run.mcap").read_bytes() for job in jobs(cli.sweep_dir)} == logs


def test_a_failing_job_does_not_sink_its_batch(cli: Cli) -> None:
    # gap=50 is valid config but no scenario can be built from it: it fails at run time
    result = cli.sweep("seed=0,1", "scenario.obstacles.gap=2,50", "scenario.max_steps=30", BATCHED)
    assert result.returncode == 1
    assert "Traceback" not in result.stdout + result.stderr
    assert "2 of 4 complete, 2 failed, 0 incomplete, 0 not started" in result.stdout
    failed = sorted(p.parent.name for p in cli.sweep_dir.glob("*/failed.json"))
    assert failed == [f"scenario.max_steps=30,scenario.obstacles.gap=50,seed={s}" for s in (0, 1)]


def test_a_bad_batch_size_is_one_line(cli: Cli) -> None:
    result = cli.sweep("seed=0,1", BATCHED, "hydra.launcher.batch_size=0")
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "troop: error: hydra.launcher.batch_size: expected at least 1, got 0"
    ]
