"""One run, from the composed config to a complete run folder.

    config -> scenario and planner -> header -> recorders -> the loop -> timing, metrics, run.json

`run.json` (the config's digest, and the sha256 and size of every output) is written last: it
marks the folder complete for as long as every output it lists is intact.
"""

from __future__ import annotations

import logging
import shlex
import sys
import time
from functools import partial
from pathlib import Path

from omegaconf import DictConfig

from pipelines.integrity import digest_entries
from troop.app.configs import digest, load_config, recording_id, resolved_config
from troop.app.lifecycle import record_run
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
from troop.config.rules import check_vehicle_indices
from troop.core.loop import RunTally, simulate
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.seeding import stream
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

log = logging.getLogger("troop")


def run(cfg: DictConfig, out_dir: Path, quiet: bool = False) -> RunTally:
    """Run the composed config `cfg` (without Hydra's own section), writing into `out_dir`."""
    started = time.perf_counter()
    config = load_config(cfg)
    scenario = build_scenario(config.scenario, config.seed)
    planner = make_planner(config.planner)
    resolved = resolved_config(cfg)
    record = config.record
    check_vehicle_indices(record.costs.listed, scenario.n_vehicles)
    rid = recording_id(scenario.name, config.seed, resolved)
    out_dir.mkdir(parents=True, exist_ok=True)
    with claimed_outputs(out_dir, wanted_files(record)):
        recorders = rerun_recorder(record, out_dir)
        if not quiet and sys.stderr.isatty():
            recorders.append(ProgressLine())
        steps = simulate(scenario, planner, stream(config.seed, "perturbation"))
        tally, outcome = record_run(
            steps,
            partial(make_header, config, scenario, planner, resolved, rid),
            recorders,
            mcap_recorder(record, out_dir),
        )
    write_timing(out_dir / TIMING_FILE, tally)
    if not quiet:
        log.info(describe(tally, outcome, judged=scenario.goal_tolerance is not None))
    if record.mcap and record.metrics:
        from pipelines.metrics import metrics  # pandas loads only when there is a log to read

        metrics(out_dir)  # the pipelines' first stage, from the log just written
        if not quiet:
            log.info(f"metrics: {out_dir / METRICS_FILE}, {out_dir / 'vehicles.parquet'}")
    wall = time.perf_counter() - started
    outputs = digest_entries(
        out_dir, sorted(p.name for p in out_dir.iterdir() if p.name in RUN_OUTPUTS)
    )
    done = {DONE_CONFIG: digest(resolved), DONE_OUTPUTS: outputs, DONE_WALL: wall}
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
