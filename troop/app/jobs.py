"""One job of a sweep: skip it when complete, redo it when not, record a failure and go on.

A job that raised would stop Hydra from calling on_multirun_end: failures are caught here,
written to failed.json and listed by the aggregate stage instead. The job's lines go to its
run.log; a terminal also gets one progress line per job, failures always reach stderr.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from pipelines.integrity import unverified
from troop.app import submitit
from troop.app.configs import digest, resolved_config
from troop.app.report import describe_line
from troop.app.session import run
from troop.app.sweep import FAILED, clear_outputs, job_lock, job_state, progress
from troop.atomic import write_json
from troop.errors import UserError

job_log = logging.getLogger("troop.job")


def run_job(cfg: DictConfig, out_dir: Path) -> None:
    """Run one sweep job in `out_dir`, unless another process holds it."""
    job = HydraConfig.get().job.override_dirname or "defaults"
    with job_lock(out_dir) as locked:
        # locked by another process: the same job is running there, its folder is left be
        outcome = job_outcome(cfg, out_dir, job) if locked else LOCKED
    report(out_dir, job, outcome)


LOCKED = "skipped: running in another process"


def report(out_dir: Path, job: str, outcome: str) -> None:
    """A job's outcome in its run.log, and a progress line on a terminal."""
    job_log.info(outcome)  # a failure's reason is in failed.json and on stderr
    if sys.stdout.isatty():
        print(f"{progress(out_dir.parent)}  ({job}: {outcome})", flush=True)


def job_outcome(cfg: DictConfig, out_dir: Path, job: str) -> str:
    early = job_start(resolved_config(cfg), out_dir, job)
    if early is not None:
        return early
    try:
        return describe_line(run(cfg, out_dir, quiet=True), judged(cfg))
    except Exception as error:
        return job_error(out_dir, job, error)
    except KeyboardInterrupt as caught:
        if not submitit.in_job():
            raise
        return submitit.interrupted(caught, job)  # its log is finished, marked incomplete


def judged(cfg: DictConfig) -> bool:
    """Whether a run of `cfg` is judged (it has a goal tolerance)."""
    return OmegaConf.select(cfg, "scenario.goal_tolerance", default=None) is not None


def job_start(resolved: dict[str, Any], out_dir: Path, job: str) -> str | None:
    """The outcome of a job (of the resolved config `resolved`) that is not to run (complete,
    or another config's folder), else None, its folder cleared of an incomplete run's outputs."""
    state = job_state(out_dir, digest(resolved))
    if state == "complete":
        (out_dir / FAILED).unlink(missing_ok=True)  # left by an earlier attempt, now stale
        return "skipped: complete with the same config"
    if state == "other":  # never marked failed, never redone: that run is another config's
        print(
            f"troop: job {job} not run: {out_dir} holds a complete run of another config; "
            "it is left as it is: choose another hydra.sweep.dir, or remove that folder to redo it",
            file=sys.stderr,
            flush=True,
        )
        return "not run: the folder holds a run of another config"
    if state == "incomplete":
        job_log.info(f"redoing an incomplete run ({unverified(out_dir)})")
        clear_outputs(out_dir)
    return None


def job_error(out_dir: Path, job: str, error: Exception) -> str:
    """A job's failure from the exception its run raised."""
    return job_failed(out_dir, job, str(error) if isinstance(error, UserError) else repr(error))


def job_failed(out_dir: Path, job: str, reason: str) -> str:
    """Record a sweep job's failure (failed.json) and say so on stderr."""
    write_json(out_dir / FAILED, {"error": reason})
    print(f"troop: job {job} failed: {reason}", file=sys.stderr, flush=True)
    return "failed"
