"""One run, from the composed config to a complete run folder.

    config -> scenario and planner -> header -> recorders -> the loop -> timing, metrics, run.json

`run.json` (the config's digest, and the sha256 and size of every output) is written last: it
marks the folder complete for as long as every output it lists is intact.
"""

from __future__ import annotations

import dataclasses
import logging
import shlex
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from pipelines.integrity import digest_entries
from troop.app.budget import check_memory
from troop.app.configs import digest, load_config, recording_id, resolved_config
from troop.app.lifecycle import Recording
from troop.app.progress import ProgressLine
from troop.app.recorders import (
    claimed_outputs,
    make_header,
    mcap_recorder,
    rerun_recorder,
    wanted_files,
)
from troop.app.report import describe, write_timing
from troop.atomic import write_json
from troop.config.rules import check_vehicle_indices, validate
from troop.config.schema import Config
from troop.core.loop import RunTally, run_steps
from troop.core.planners import make_planner
from troop.core.planners.base import Planner
from troop.core.scenario import Scenario, build_scenario, check_contour
from troop.log_contract import (
    DONE_CONFIG,
    DONE_FILE,
    DONE_OUTPUTS,
    DONE_WALL,
    METRICS_FILE,
    RECORDING_FILE,
    RUN_OUTPUTS,
    TIMING_FILE,
)
from troop.record.recorder import RunOutcome

log = logging.getLogger("troop")


@dataclass(frozen=True)
class Prepared:
    """A run's checked config, built scenario and planner: every check passed, nothing written."""

    config: Config
    scenario: Scenario
    planner: Planner
    resolved: dict[str, Any]


kept: Prepared | None = None  # prepared before Hydra made the run folder (troop.app.preflight)


def prepare(cfg: DictConfig, keep: bool = False) -> Prepared:
    """Check `cfg` and build what it runs; raises UserError before any large allocation or write.

    keep=True holds the result for the `run` of the same config that follows (a single run is
    checked before Hydra writes its folder, then run without building it twice).
    """
    global kept
    held, kept = kept, None
    if held is not None and not keep and held.resolved == resolved_config(cfg):
        return held
    config = load_config(cfg)  # first: it names a key left without a value
    prepared = built(config, resolved_config(cfg))
    kept = prepared if keep else None
    return prepared


def built(config: Config, resolved: dict[str, Any]) -> Prepared:
    """The scenario and planner of a checked config (`resolved`: its resolved form)."""
    check_memory(config)  # before the scenario's arrays: the estimate needs the config only
    scenario = build_scenario(config.scenario, config.seed)
    planner = make_planner(config.planner, scenario)
    check_contour(scenario, planner.contour)
    check_vehicle_indices(config.record.costs.listed, scenario.n_vehicles)
    return Prepared(config, scenario, planner, resolved)


def reseeded(like: Prepared, resolved: dict[str, Any]) -> tuple[Config, dict[str, Any]] | None:
    """`like`'s Config with the seed of `resolved` (a resolved config), checked as
    `load_config` checks it, when the two differ in their seed alone (else None): a sweep's
    jobs that differ only in their seed share the first one's checked Config."""
    seed = resolved.get("seed")
    if type(seed) is not int or resolved != {**like.resolved, "seed": seed}:
        return None
    config = dataclasses.replace(like.config, seed=seed)
    validate(config)
    return config, resolved


def judged(prepared: Prepared) -> bool:
    """Whether its run is judged: its scenario has a goal tolerance."""
    return prepared.scenario.goal_tolerance is not None


@dataclass(frozen=True)
class OpenRun:
    """A run whose outputs are claimed and whose recorders are built (not started)."""

    prepared: Prepared
    out_dir: Path
    recording: Recording
    started: float  # perf_counter when the run began
    quiet: bool


@contextmanager
def opened(prepared: Prepared, out_dir: Path, started: float, quiet: bool) -> Iterator[OpenRun]:
    """Claim the run's outputs in `out_dir` and build its recorders, for the block's steps
    (claimed files never written are removed again if it raises)."""
    config, resolved = prepared.config, prepared.resolved
    record = config.record
    rid = recording_id(prepared.scenario.name, config.seed, resolved)
    out_dir.mkdir(parents=True, exist_ok=True)
    with claimed_outputs(out_dir, wanted_files(record)):
        recorders = rerun_recorder(record, out_dir)
        if not quiet and sys.stderr.isatty():
            recorders.append(ProgressLine())
        header = partial(make_header, config, prepared.scenario, prepared.planner, resolved, rid)
        recording = Recording(header, recorders, mcap_recorder(record, out_dir))
        yield OpenRun(prepared, out_dir, recording, started, quiet)


def run(cfg: DictConfig, out_dir: Path, quiet: bool = False) -> RunTally:
    """Run the composed config `cfg` (without Hydra's own section), writing into `out_dir`."""
    started = time.perf_counter()
    return run_prepared(prepare(cfg), out_dir, started, quiet)


def run_prepared(prepared: Prepared, out_dir: Path, started: float, quiet: bool) -> RunTally:
    """Run what `prepare` built into `out_dir` (the run began at perf_counter `started`)."""
    with opened(prepared, out_dir, started, quiet) as current:
        steps = run_steps(prepared.config, prepared.scenario, prepared.planner)
        _, outcome = current.recording.run(steps)
    return finish_run(current, outcome)


def finish_run(current: OpenRun, outcome: RunOutcome) -> RunTally:
    """After the recorders closed: timing, the summary, metrics, and run.json last."""
    out_dir, quiet, tally = current.out_dir, current.quiet, current.recording.tally
    record = current.prepared.config.record
    write_timing(out_dir / TIMING_FILE, tally)
    if not quiet:
        log.info(describe(tally, outcome, judged=judged(current.prepared)))
    if record.mcap and record.metrics:
        from pipelines.metrics import metrics  # pandas loads only when there is a log to read

        metrics(out_dir)  # the pipelines' first stage, from the log just written
        if not quiet:
            log.info(f"metrics: {out_dir / METRICS_FILE}, {out_dir / 'vehicles.parquet'}")
    wall = time.perf_counter() - current.started
    outputs = digest_entries(
        out_dir, sorted(p.name for p in out_dir.iterdir() if p.name in RUN_OUTPUTS)
    )
    done = {DONE_CONFIG: digest(current.prepared.resolved), DONE_OUTPUTS: outputs, DONE_WALL: wall}
    write_json(out_dir / DONE_FILE, done)
    if not quiet:
        log.info(where(out_dir, record.rrd))
    return tally


def where(out_dir: Path, rrd: bool) -> str:
    """The run's folder, and the command that opens its recording."""
    lines = [f"run folder: {out_dir}"]
    if rrd:
        lines.append(f"open the recording: rerun {shlex.quote(str(out_dir / RECORDING_FILE))}")
    return "\n".join(lines)
