"""Sweeps: folder names, resuming, failures and progress around Hydra's launchers.

A sweep folder is named after the sweep's own overrides (`sweep_name`), so re-running the same
command resumes in the same folder while any other sweep, started when it may, gets its own.
Each job's folder holds `run.json` once its outputs are complete (with the digest of its config),
or `failed.json` when it failed; a re-run skips the first kind, redoes the rest.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import re
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from hydra._internal.utils import get_args_parser
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from troop.app import signals
from troop.atomic import write_json
from troop.log_contract import DONE_FILE as DONE
from troop.log_contract import FAILED_FILE as FAILED
from troop.log_contract import LOG_FILE, RECORDING_FILE, RUN_OUTPUTS

SWEEP = "sweep.json"


def sweep_name() -> str:
    """`<overrides>-<digest>` of this command's own overrides (Hydra's aside).

    Registered with use_cache: Hydra copies the cache into every job's config, so all jobs of a
    sweep, in any process, resolve the same folder.
    """
    args, _ = get_args_parser().parse_known_args(sys.argv[1:])
    overrides = sorted(o for o in args.overrides if not o.lstrip("+~").startswith("hydra"))
    key = json.dumps([args.config_name, args.config_dir, args.config_path, overrides])
    readable = re.sub(r"[^A-Za-z0-9._=,+-]+", "_", "_".join(overrides))[:80] or "defaults"
    return f"{readable}-{hashlib.sha256(key.encode()).hexdigest()[:8]}"


OmegaConf.register_new_resolver("troop.sweep_name", sweep_name, use_cache=True)


def job_state(folder: Path, config_digest: str) -> str:
    """'new', 'complete' (same config, every output still there), 'other' (another config) or
    'incomplete'."""
    done = folder / DONE
    if done.exists():
        try:
            recorded = json.loads(done.read_text())
        except ValueError:
            recorded = {}
        intact = all((folder / name).exists() for name in recorded.get("outputs", []))
        if recorded.get("config_digest") == config_digest and intact:
            return "complete"
        if recorded.get("config_digest") not in (None, config_digest):
            return "other"
    leftovers = [name for name in (*RUN_OUTPUTS, FAILED) if (folder / name).exists()]
    return "incomplete" if leftovers else "new"


@contextmanager
def job_lock(folder: Path) -> Iterator[bool]:
    """Hold an exclusive lock on a job's folder (`.lock`), or yield False if another process
    holds it. The lock goes with the process, so a crashed job never leaves it behind."""
    with (folder / ".lock").open("a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def clear_outputs(folder: Path) -> None:
    """Remove an incomplete or failed job's outputs before it is redone."""
    for name in (*RUN_OUTPUTS, FAILED, DONE):
        (folder / name).unlink(missing_ok=True)


def count_jobs(task_overrides: list[str]) -> int:
    """How many jobs the basic sweeper makes of these overrides (the product of the sweeps)."""
    total = 1
    for override in OverridesParser.create().parse_overrides(task_overrides):
        if override.is_sweep_override():
            total *= len(list(override.sweep_string_iterator()))
    return total


def progress(sweep_dir: Path) -> str:
    """'done/total done, failed, left' from the job folders on disk."""
    try:
        total = json.loads((sweep_dir / SWEEP).read_text())["jobs"]
    except (OSError, ValueError, KeyError):
        return ""
    done = len(list(sweep_dir.glob(f"*/{DONE}")))
    failed = len(list(sweep_dir.glob(f"*/{FAILED}")))
    return f"sweep: {done}/{total} done, {failed} failed, {total - done - failed} left"


class SweepCallbacks(Callback):
    """Refuse a used run folder; describe a sweep before it starts, aggregate it when it ends."""

    sweep_dir: Path | None = None  # the sweep this process started, until it is aggregated

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        folder = Path(config.hydra.run.dir)
        used = [name for name in (LOG_FILE, RECORDING_FILE) if (folder / name).exists()]
        if used:
            print(
                f"troop: error: run folder {folder} already holds {used[0]}; "
                "choose another hydra.run.dir",
                file=sys.stderr,
            )
            sys.exit(2)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        folder = Path(config.hydra.sweep.dir)
        folder.mkdir(parents=True, exist_ok=True)
        overrides = [str(o) for o in config.hydra.overrides.task]
        jobs = count_jobs(overrides)
        write_json(folder / SWEEP, {"argv": sys.argv, "overrides": overrides, "jobs": jobs})
        SweepCallbacks.sweep_dir = folder
        signals.started()  # a signal ends the sweep cleanly (and reaches joblib's workers)
        print(f"sweep {folder}: {jobs} jobs", flush=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        finish_sweep()


def finish_sweep(failures_exit: bool = True) -> None:
    """Aggregate the sweep this process ran (also when Hydra stopped early) into its tables and
    one figure; exit 1 when a run failed (unless the sweep is already exiting)."""
    folder, SweepCallbacks.sweep_dir = SweepCallbacks.sweep_dir, None
    if folder is None:
        return
    from pipelines.aggregate import aggregate, find_runs  # pandas and scipy load only now

    if not find_runs([folder]):  # stopped before its first job
        print(f"sweep {folder}: {totals(folder, [])}")
        return
    try:
        runs, summary = aggregate([folder])
        figure = sweep_figure(folder, runs, summary)
    except Exception as error:  # the sweep's runs are on disk whatever happens here
        print(f"troop: error: aggregating sweep {folder}: {error}", file=sys.stderr)
        sys.exit(1)
    rows = [row for _, row in runs.iterrows() if was_started(Path(row["run"]), row["status"])]
    bad = [row for row in rows if row["status"] != "complete"]
    shown = f", {figure.relative_to(folder)}" if figure else ""
    statuses = [row["status"] for row in rows]
    print(f"sweep {folder}: {totals(folder, statuses)}; runs.csv, summary.csv{shown}")
    for row in bad:
        print(f"  {row['status']}: {Path(row['run']).name}: {row['reason']}", file=sys.stderr)
    if bad and failures_exit:
        sys.exit(1)


def was_started(job: Path, status: str) -> bool:
    """Whether a job folder holds anything of a run: Hydra makes the folder (.hydra/, run.log)
    before the job starts, so a sweep stopped right then leaves one that holds nothing else."""
    return status != "failed" or any((job / name).exists() for name in (*RUN_OUTPUTS, FAILED))


def totals(folder: Path, statuses: list[str]) -> str:
    """'N of M complete, F failed, I incomplete, S not started': the statuses of the job folders
    that were started against the sweep's job count (sweep.json)."""
    try:
        jobs = int(json.loads((folder / SWEEP).read_text())["jobs"])
    except (OSError, ValueError, KeyError, TypeError):
        jobs = 0
    complete, incomplete = statuses.count("complete"), statuses.count("incomplete")
    failed = len(statuses) - complete - incomplete
    total = max(jobs, len(statuses))
    return (
        f"{complete} of {total} complete, {failed} failed, {incomplete} incomplete, "
        f"{total - len(statuses)} not started"
    )


def sweep_figure(folder: Path, runs: Any, summary: Any) -> Path | None:
    """The success rate against the first swept parameter (seed aside), if there is one."""
    swept = [c for c in summary.columns if c in runs.columns and c not in ("run", "status")]
    if not swept or not (runs["status"] == "complete").any():
        return None
    from pipelines.figures import table_figure

    return table_figure(folder / "runs.parquet", "success", swept[0])
