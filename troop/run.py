"""`python -m troop.run`: compose a scenario with Hydra, run it, log it to the run folder.

python -m troop.run scenario=two_groups seed=3
python -m troop.run -m seed='range(0,50)' planner.n_directions=36,72
"""

# ruff: noqa: E402  (Ctrl-C is taken over before the slow imports below)
from __future__ import annotations

import signal
import sys


def interrupted_while_starting(signum: int, frame: object) -> None:
    """Ctrl-C during the imports or Hydra's composition: nothing to finish, so no traceback."""
    print("troop: error: interrupted before the run started; no run.mcap written", file=sys.stderr)
    raise SystemExit(130)


if __name__ == "__main__":  # the CLI only: importing troop.run leaves Ctrl-C alone
    signal.signal(signal.SIGINT, interrupted_while_starting)

import dataclasses
import importlib.util
import logging
import time
from pathlib import Path
from typing import Any

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, ListConfig, OmegaConf

from pipelines.files import write_json
from troop.config import Config, Viewer
from troop.errors import UserError
from troop.record.guard import HeldInterrupts, interrupts_held
from troop.record.mcap_log import McapRecorder
from troop.record.progress import ProgressLine
from troop.recorder import Recorder, Recorders, RunOutcome, cost_vehicles
from troop.scenario import build_scenario
from troop.seeding import stream
from troop.simulation import RunSummary, Scenario, simulate
from troop.sweep import (
    DONE,
    FAILED,
    OUTPUTS,
    clear_outputs,
    digest,
    finish_sweep,
    job_lock,
    job_state,
    progress,
)
from troop.validate import check_vehicle_indices, validate

log = logging.getLogger("troop")
job_log = logging.getLogger("troop.job")
ConfigStore.instance().store(name="troop_schema", node=Config)


def config_path() -> str:
    """The shipped configs: the installed package's, else the checkout's `conf/`."""
    if importlib.util.find_spec("troop.conf") is not None:
        return "pkg://troop.conf"
    return str(Path(__file__).resolve().parent.parent / "conf")


def fail(message: str, code: int = 2) -> None:
    print(f"troop: error: {message}", file=sys.stderr)
    sys.exit(code)


def check_known_keys(node: Any, key: str = "") -> None:
    """Refuse keys the schema does not declare: `+planner.foo=1` would be ignored silently."""
    if isinstance(node, DictConfig):
        schema = OmegaConf.get_type(node)
        typed = dataclasses.is_dataclass(schema)
        declared = {f.name for f in dataclasses.fields(schema)} if typed else set()
        for name in node:
            path = f"{key}.{name}" if key else str(name)
            if typed and name not in declared:
                raise UserError(
                    f"{path}: unknown key ({schema.__name__} has no {name!r}); "
                    "a '+' or '++' override adds a key that troop never reads"
                )
            check_known_keys(node[name], path)  # None for an unset optional section
    elif isinstance(node, ListConfig):
        for i, item in enumerate(node):
            check_known_keys(item, f"{key}[{i}]")


def resolved_config(cfg: DictConfig) -> dict[str, Any]:
    return OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)


def run(cfg: DictConfig, out_dir: Path, quiet: bool = False) -> RunSummary:
    """Run the composed config `cfg` (without Hydra's own section), writing into `out_dir`.

    `run.json` (the config's digest) is written last: it marks the run folder complete.
    """
    started = time.perf_counter()
    check_known_keys(cfg)
    config: Config = OmegaConf.to_object(cfg)
    validate(config)
    scenario = build_scenario(config.scenario, config.seed)
    resolved = resolved_config(cfg)
    out_dir.mkdir(parents=True, exist_ok=True)
    recorders = open_recorders(config, scenario, resolved, out_dir)
    if not quiet and sys.stderr.isatty():
        recorders.append(ProgressLine(scenario.max_steps))
    recorder = HeldInterrupts(Recorders(recorders))
    summary = simulate(scenario, config.planner, stream(config.seed, "perturbation"), recorder)
    write_timing(out_dir / "timing.json", summary)
    if not quiet:
        log.info(describe(summary))
    if config.record.mcap and config.record.metrics:
        from pipelines.metrics import metrics  # pandas loads only when there is a log to read

        metrics(out_dir)  # the pipelines' first stage, from the log just written
        if not quiet:
            log.info(f"metrics: {out_dir / 'metrics.json'}, {out_dir / 'vehicles.parquet'}")
    wall = time.perf_counter() - started
    outputs = sorted(p.name for p in out_dir.iterdir() if p.name in OUTPUTS)
    done = {"config_digest": digest(resolved), "outputs": outputs, "wall_seconds": wall}
    write_json(out_dir / DONE, done)
    return summary


def open_recorders(
    config: Config, scenario: Scenario, resolved: dict[str, Any], out_dir: Path
) -> list[Recorder]:
    """The recorders `record` asks for; an existing output file is never overwritten."""
    record = config.record
    check_vehicle_indices(record.costs.listed, scenario.n_vehicles)
    vehicles = cost_vehicles(record.costs, scenario.n_vehicles)
    # Claim every output file first (exclusive create): a second run started into the same
    # folder stops here, before it can touch the first one's files.
    claimed: list[Path] = []
    try:
        for name, wanted in (("run.rrd", record.rrd), ("run.mcap", record.mcap)):
            if wanted:
                (out_dir / name).open("xb").close()
                claimed.append(out_dir / name)
    except FileExistsError as error:
        for path in claimed:
            path.unlink()
        message = f"{error.filename} exists already; a run folder is never overwritten"
        raise UserError(message) from None
    recorders: list[Recorder] = []
    try:
        with interrupts_held():  # a Ctrl-C now arrives once both are open, and closes them
            if record.rrd or record.viewer is not Viewer.none:
                from troop.record.rerun_log import RerunRecorder  # rerun loads only when used

                path = out_dir / "run.rrd" if record.rrd else None
                rid = recording_id(scenario.name, config.seed, resolved)
                rerun = RerunRecorder(scenario, config.planner, record, vehicles, rid, path)
                recorders.append(rerun)
            if record.mcap:
                mcap = out_dir / "run.mcap"
                recorders.append(McapRecorder(mcap, scenario, resolved, vehicles, record.map_cells))
    except BaseException as error:
        Recorders(recorders).close(RunOutcome(False, 0, type(error).__name__))
        for path in claimed:
            if path.exists() and path.stat().st_size == 0:
                path.unlink()  # claimed but never written
        raise
    return recorders


def recording_id(scenario: str, seed: int, resolved: dict[str, Any]) -> str:
    """Names a run in the viewer: the same config and seed replace, other configs stay apart."""
    simulated = {k: v for k, v in resolved.items() if k != "record"}
    return f"{scenario}-seed{seed}-{digest(simulated)[:8]}"


def write_timing(path: Path, summary: RunSummary) -> None:
    """Wall-clock planner time per step: a sidecar, so run.mcap stays byte-identical."""
    seconds = summary.planner_seconds
    data = {
        "steps": summary.steps,
        "planner_seconds_total": sum(seconds),
        "planner_ms_per_step": 1e3 * sum(seconds) / max(len(seconds), 1),
        "planner_seconds": seconds,
    }
    write_json(path, data)


def describe_line(summary: RunSummary) -> str:
    """The summary in one line, for a sweep's jobs."""
    arrived = int((summary.arrival_step >= 0).sum())
    return f"{arrived}/{len(summary.arrival_step)} arrived in {summary.steps} steps"


def describe(summary: RunSummary) -> str:
    """A short summary: steps, who arrived when, the smallest separation."""
    arrivals = summary.arrival_step
    arrived = int((arrivals >= 0).sum())
    lines = [
        f"steps: {summary.steps} ({summary.outcome.reason})",
        f"arrived: {arrived} of {len(arrivals)} vehicles",
    ]
    if len(arrivals) <= 20:
        lines += [
            f"  vehicle {i}: " + (f"step {a}" if a >= 0 else "did not arrive")
            for i, a in enumerate(arrivals.tolist())
        ]
    if len(arrivals) > 1:
        lines.append(f"smallest separation: {summary.min_separation:.3f}")
    return "\n".join(lines)


@hydra.main(version_base="1.3", config_path=config_path(), config_name="config")
def main(cfg: DictConfig) -> None:
    if signal.getsignal(signal.SIGINT) is interrupted_while_starting:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # simulate() finishes run.mcap
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        if HydraConfig.get().mode is RunMode.MULTIRUN:
            run_job(cfg, out_dir)
        else:
            run(cfg, out_dir)
    except UserError as error:
        fail(str(error))
    except KeyboardInterrupt:
        mcap = out_dir / "run.mcap"
        if not mcap.exists():
            fail("interrupted before the run started; no run.mcap written", 130)
        fail(f"interrupted; {mcap} is finished and marked incomplete", 130)


def run_job(cfg: DictConfig, out_dir: Path) -> None:
    """One job of a sweep: skip it when complete, redo it when not, record a failure and go on.

    A job that raised would stop Hydra from calling on_multirun_end: failures are caught here,
    written to failed.json and listed by the aggregate stage instead. The job's lines go to its
    run.log; a terminal also gets one progress line per job, failures always reach stderr.
    """
    job = HydraConfig.get().job.override_dirname or "defaults"
    with job_lock(out_dir) as locked:
        if not locked:  # the same job is running in another process: leave its folder be
            outcome = "skipped: running in another process"
        else:
            outcome = job_outcome(cfg, out_dir, job)
    job_log.info(outcome)  # a failure's reason is in failed.json and on stderr
    if sys.stdout.isatty():
        print(f"{progress(out_dir.parent)}  ({job}: {outcome})", flush=True)


def job_outcome(cfg: DictConfig, out_dir: Path, job: str) -> str:
    state = job_state(out_dir, digest(resolved_config(cfg)))
    if state == "complete":
        (out_dir / FAILED).unlink(missing_ok=True)  # left by an earlier attempt, now stale
        return "skipped: complete with the same config"
    if state == "other":
        return job_failed(out_dir, job, f"{out_dir} holds a run of another config")
    if state == "incomplete":
        job_log.info("redoing an incomplete run")
        clear_outputs(out_dir)
    try:
        return describe_line(run(cfg, out_dir, quiet=True))
    except Exception as error:
        reason = str(error) if isinstance(error, UserError) else repr(error)
        return job_failed(out_dir, job, reason)


def job_failed(out_dir: Path, job: str, reason: str) -> str:
    """Record a sweep job's failure (failed.json) and say so on stderr."""
    write_json(out_dir / FAILED, {"error": reason})
    print(f"troop: job {job} failed: {reason}", file=sys.stderr, flush=True)
    return "failed"


def entry() -> None:
    """The command: Hydra's app, and the aggregate of a sweep however it ended."""
    try:
        main()
    except KeyboardInterrupt:
        finish_sweep(failures_exit=False)
        fail("sweep interrupted; run the same command again to finish it", 130)
    except BaseException:
        finish_sweep(failures_exit=False)
        raise
    finish_sweep()


if __name__ == "__main__":
    entry()
