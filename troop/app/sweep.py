"""Sweeps: folder names, resuming, failures and progress around Hydra's launchers.

A sweep folder is named after the sweep's own overrides (`sweep_name`), so re-running the same
command resumes in the same folder while any other sweep, started when it may, gets its own.
Each job's folder holds `run.json` once its outputs are complete (with the digest of its config
and of every output), or `failed.json` when it failed; a re-run skips a job whose run.json
verifies (the same config, every output it lists intact: pipelines.integrity), redoes the rest.
"""

from __future__ import annotations

import fcntl
import hashlib
import itertools
import json
import os
import re
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from hydra import compose
from hydra._internal.utils import get_args_parser
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from pipelines.integrity import read_recorded, unverified
from troop.app import ray_local, signals, submitit
from troop.app.configs import resolved_config
from troop.atomic import write_json
from troop.config.rules import safe_name
from troop.errors import ConfigError, UserError
from troop.log_contract import COMPLETE, INCOMPLETE, LOG_FILE, RECORDING_FILE, RUN_OUTPUTS, UNLOGGED
from troop.log_contract import DONE_FILE as DONE
from troop.log_contract import FAILED_FILE as FAILED

SWEEP = "sweep.json"
USED = (LOG_FILE, RECORDING_FILE, *RUN_OUTPUTS, DONE, FAILED, SWEEP)  # an earlier run's files


COMPOSED: list[str] = []  # the digest of what the sweep composes (set by on_multirun_start)


def sweep_name() -> str:
    """`<overrides>-<digest>` of this command's own overrides (Hydra's aside) and of the config
    they compose (`COMPOSED`, set by on_multirun_start before it first resolves the folder): the
    same command resumes in the same folder, and the same command after a config file changed
    (an edited scenario) gets a folder of its own.

    Registered with use_cache: Hydra copies the cache into every job's config, so all jobs of a
    sweep, in any process, resolve the same folder.
    """
    args, _ = get_args_parser().parse_known_args(sys.argv[1:])
    overrides = sorted(o for o in args.overrides if not o.lstrip("+~").startswith("hydra"))
    key = json.dumps([args.config_name, args.config_dir, args.config_path, overrides])
    key += "".join(COMPOSED[-1:])
    readable = re.sub(r"[^A-Za-z0-9._=,+-]+", "_", "_".join(overrides))[:80] or "defaults"
    return f"{readable}-{hashlib.sha256(key.encode()).hexdigest()[:8]}"


def composed_digest(root: DictConfig) -> str:
    """sha256 of the composed config without Hydra's section (in a multirun, the config before
    the swept values: every job's config less what it sweeps), as it is logged: options that
    are off left out (`resolved_config`), so that a new option, off, does not move a sweep's
    folder."""
    try:
        task = OmegaConf.masked_copy(root, [str(k) for k in root if k != "hydra"])
        values: Any = resolved_config(task)
    except Exception as error:  # an interpolation that fails here fails in every job too
        values = {"unresolved": type(error).__name__}  # (its jobs report it)
    return hashlib.sha256(json.dumps(values, sort_keys=True, default=str).encode()).hexdigest()


def sweep_digest(config_name: str | None, overrides: list[str]) -> str:
    """The digest of what a sweep of `overrides` composes today: the config less its swept
    values, and the config of each option of every swept config group (`scenario=a,mine`: an
    edit of mine.yaml changes it, as an edit of a file every job uses does)."""
    fixed: list[str] = []
    sweeps = []
    for override in OverridesParser.create().parse_overrides(overrides):
        if override.is_sweep_override():
            sweeps.append(override)
        else:
            fixed.append(str(override.input_line))
    base = compose(config_name, overrides=fixed)
    digests = [composed_digest(base)]
    groups = [
        [f"{o.get_key_element()}={v}" for v in o.sweep_string_iterator()]
        for o in sweeps
        if isinstance(OmegaConf.select(base, o.key_or_group.lstrip("+~"), default=None), DictConfig)
    ]
    for choice in itertools.product(*groups) if groups else []:
        digests.append(composed_digest(compose(config_name, overrides=[*fixed, *choice])))
    return hashlib.sha256("".join(digests).encode()).hexdigest()


def job_dirname(override_dirname: str) -> str:
    """A job's folder name from its overrides: one path component inside the sweep folder.

    `/` and `%` are written `%2F` and `%25` (so `x=a/b` and `x=a_b` stay apart), no overrides
    is `defaults`, and a name too long for the file system is cut and given a digest.
    """
    name = override_dirname.replace("%", "%25").replace("/", "%2F") or "defaults"
    if name in (".", ".."):
        name = name.replace(".", "%2E")
    if len(name.encode()) > 200:
        digest = hashlib.sha256(name.encode()).hexdigest()[:8]
        name = f"{name.encode()[:180].decode(errors='ignore')}-{digest}"
    return name


OmegaConf.register_new_resolver("troop.sweep_name", sweep_name, use_cache=True)
OmegaConf.register_new_resolver("troop.job_dirname", job_dirname)


def job_state(folder: Path, config_digest: str) -> str:
    """'new', 'complete' (same config, every output run.json lists intact: the same sha256 and
    size), 'other' (another config) or 'incomplete' (redone: also a run.json without digests,
    from an older troop, or one that cannot be read)."""
    recorded = read_recorded(folder)
    if recorded.exists:
        if recorded.config_digest == config_digest and unverified(folder) is None:
            return "complete"
        if recorded.config_digest not in (None, config_digest):
            return "other"
    leftovers = [name for name in (*RUN_OUTPUTS, FAILED, DONE) if (folder / name).exists()]
    return "incomplete" if leftovers else "new"


LOCK = ".lock"


@contextmanager
def job_lock(folder: Path) -> Iterator[bool]:
    """Hold an exclusive lock on a job's folder (`.lock`), or yield False if another process
    holds it. The lock goes with the process, so a crashed job never leaves it behind. While it
    is held the file names the process that holds it (`running_jobs`)."""
    with (folder / LOCK).open("a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        try:
            handle.truncate(0)
            handle.write(f"{os.getpid()}\n")
            handle.flush()
            yield True
        finally:
            handle.truncate(0)
            fcntl.flock(handle, fcntl.LOCK_UN)


def running_jobs(sweep_dir: Path) -> set[int]:
    """The processes that run a job of the sweep in `sweep_dir` now: each held lock's pid."""
    pids = set()
    for lock in sweep_dir.glob(f"*/{LOCK}"):
        try:
            with lock.open() as handle:
                try:
                    fcntl.flock(handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
                except BlockingIOError:  # held: by the pid it names (once it has written it)
                    holder = handle.read().strip()
                    pids.update([int(holder)] if holder.isdigit() else [])
                else:
                    fcntl.flock(handle, fcntl.LOCK_UN)
        except OSError:
            continue
    return pids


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


WATCH_SECONDS = 5.0  # how often a submitit sweep's terminal line is refreshed


def queue_line(sweep_dir: Path) -> str:
    """'done/total done, failed, running, queued' of a sweep whose jobs run in processes of
    their own (running: a job's lock is held, `running_jobs`)."""
    line = progress(sweep_dir)
    if not line:
        return ""
    done_failed, _, left = line.rpartition(", ")
    running = len(running_jobs(sweep_dir))
    queued = int(left.split()[0]) - running
    return f"{done_failed}, {running} running, {max(queued, 0)} queued"


def watch_queue(sweep_dir: Path) -> None:
    """In a terminal, the line of a submitit sweep whenever it changes, until its aggregate:
    its jobs' own progress lines go to their submitit logs."""
    if not sys.stdout.isatty():
        return

    def watch() -> None:
        shown = ""
        while SweepCallbacks.sweep_dir == sweep_dir:
            line = queue_line(sweep_dir)
            if line != shown:
                print(line, flush=True)
                shown = line
            time.sleep(WATCH_SECONDS)

    threading.Thread(target=watch, name="troop-queue", daemon=True).start()


def refuse_changed_config(folder: Path, config_name: str | None, composed: dict[str, str]) -> None:
    """Stop when `folder` holds a sweep whose config files changed since it ran (hydra.sweep.dir
    names the old folder): its complete jobs are another config's now, never to be redone,
    marked failed or resumed into. `composed` maps each sweep's overrides (JSON) to the digest
    of what they composed then (sweep.json)."""
    for key, then in composed.items():
        try:
            now = sweep_digest(config_name, json.loads(key))
        except Exception:  # that sweep no longer composes: none of its jobs can be resumed
            continue
        if now != then:
            print(
                f"troop: error: sweep folder {folder} holds runs of `{' '.join(json.loads(key))}` "
                "made before a config file it composes changed; choose another hydra.sweep.dir, "
                f"or remove {folder} to redo them",
                file=sys.stderr,
            )
            sys.exit(2)


class SweepCallbacks(Callback):
    """Refuse a used run folder; describe a sweep before it starts, aggregate it when it ends."""

    sweep_dir: Path | None = None  # the sweep this process started, until it is aggregated

    started_ns = 0  # when this process's sweep started: older run.json files were skipped

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        """Before Hydra creates the run folder (and its .hydra/): refuse a name that would put it
        elsewhere, and a folder that holds anything of an earlier run."""
        name = OmegaConf.select(config, "scenario.name", default=None)
        try:
            safe_name(str(name), "scenario.name")  # the default hydra.run.dir is named by it
        except ConfigError as error:
            print(f"troop: error: {error}", file=sys.stderr)
            sys.exit(2)
        folder = Path(config.hydra.run.dir)
        earlier = (*USED, f"{config.hydra.job.name}.log", str(config.hydra.output_subdir))
        used = [name for name in earlier if (folder / name).exists()]
        if used:
            print(
                f"troop: error: run folder {folder} already holds {used[0]} of an earlier run; "
                "choose another hydra.run.dir",
                file=sys.stderr,
            )
            sys.exit(2)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            submitit.prepare(config)  # a submitit launcher: installed, Slurm here, its memory
        except UserError as error:  # Hydra would turn an exception here into a warning
            print(f"troop: error: {error}", file=sys.stderr)
            sys.exit(2)
        overrides = [str(o) for o in config.hydra.overrides.task]
        name = kwargs.get("config_name")
        try:
            COMPOSED.append(sweep_digest(name, overrides))  # before the folder's name is resolved
        except Exception:  # (a glob sweep, say): what Hydra composed, its jobs say what is wrong
            COMPOSED.append(composed_digest(config))
        folder = Path(config.hydra.sweep.dir)
        try:
            composed = dict(json.loads((folder / SWEEP).read_text()).get("composed", {}))
        except (OSError, ValueError, AttributeError):
            composed = {}
        refuse_changed_config(folder, name, composed)
        folder.mkdir(parents=True, exist_ok=True)
        jobs = count_jobs(overrides)
        composed[json.dumps(sorted(overrides))] = COMPOSED[-1]
        about = {"argv": sys.argv, "overrides": overrides, "jobs": jobs}
        write_json(folder / SWEEP, {**about, "composed": composed})
        ray_local.start(config, lambda: running_jobs(folder))  # a local Ray: troop starts it
        SweepCallbacks.sweep_dir = folder
        SweepCallbacks.started_ns = time.time_ns()
        signals.started()  # a signal ends the sweep cleanly (and reaches its workers)
        print(f"sweep {folder}: {jobs} jobs", flush=True)
        if submitit.launcher_option(config) is not None:
            watch_queue(folder)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        finish_sweep()


def finish_sweep(failures_exit: bool = True) -> None:
    """Aggregate the sweep this process ran (also when Hydra stopped early) into its tables and
    one figure; exit 1 when a run failed (unless the sweep is already exiting). A local Ray
    that troop started is shut down first: no job of it can still be running then."""
    ray_local.shutdown()
    folder, SweepCallbacks.sweep_dir = SweepCallbacks.sweep_dir, None
    started, SweepCallbacks.started_ns = SweepCallbacks.started_ns, 0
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
    bad = [row for row in rows if row["status"] not in (COMPLETE, UNLOGGED)]
    shown = f", {figure.relative_to(folder)}" if figure else ""
    statuses = [row["status"] for row in rows]
    summary_line = totals(folder, statuses) + skipped_clause(runs, started)
    print(f"sweep {folder}: {summary_line}; runs.csv, summary.csv{shown}")
    for row in bad:
        print(f"  {row['status']}: {Path(row['run']).name}: {row['reason']}", file=sys.stderr)
    if bad and failures_exit:
        sys.exit(1)


def skipped_clause(runs: Any, started_ns: int) -> str:
    """' (N skipped: ...)' for the complete jobs this sweep found done (their run.json is older
    than the sweep: a job is skipped only when it holds a complete run of its own config)."""
    skipped = 0
    for run in runs.loc[runs["status"].isin([COMPLETE, UNLOGGED]), "run"]:
        try:
            skipped += (Path(run) / DONE).stat().st_mtime_ns < started_ns
        except OSError:
            continue
    if not skipped:
        return ""
    return f" ({skipped} skipped: already complete from an earlier run with the same config)"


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
    unlogged = statuses.count(UNLOGGED)
    complete, incomplete = statuses.count(COMPLETE) + unlogged, statuses.count(INCOMPLETE)
    failed = len(statuses) - complete - incomplete
    total = max(jobs, len(statuses))
    without = f" ({unlogged} without a log: record.mcap=false)" if unlogged else ""
    return (
        f"{complete} of {total} complete{without}, {failed} failed, {incomplete} incomplete, "
        f"{total - len(statuses)} not started"
    )


def sweep_figure(folder: Path, runs: Any, summary: Any) -> Path | None:
    """The success rate against the first swept parameter (seed aside), if there is one."""
    swept = [c for c in summary.columns if c in runs.columns and c not in ("run", "status")]
    if not swept or not (runs["status"] == "complete").any():
        return None
    from pipelines.figures import table_figure

    return table_figure(folder / "runs.parquet", "success", swept[0])
