"""Metrics of one run, from its log: `metrics.json` (run level) and `vehicles.parquet`/`.csv`.

    python -m pipelines.metrics RUN_FOLDER_OR_MCAP [...]

Definitions (README, "Metrics"): a vehicle arrives at the first pose within the goal tolerance;
its path length is the sum of its step lengths, its path ratio (arrived vehicles only) that over
the straight line from the start to the edge of the goal's tolerance disc; separations are to the
nearest other vehicle at each pose; clearances are distances to obstacle centres in units of their
widths, each obstacle where it is at that pose (moving obstacles: `/world/obstacle_poses`). All
are distances in the run's D dimensions (a 3-D run: the tolerance a ball, the obstacles balls);
a heading change is the turn between two poses' headings (angles in the plane, the angle
between unit vectors in 3-D).

A vehicle is stuck (the potential field's local minimum) when it is away from its goal and got
less than `stuck_progress` closer to it over the last `stuck_window` steps. Away: not arrived,
with a goal tolerance; without one (`passino`), farther from the goal than lambda_i (1 + f) at
every pose of the window (lambda_i its step, f the perturbation's fraction, 0 when it is off).
That is how near the planner's own steps bring a vehicle: within lambda_i of the goal, a whole
step toward the cheapest contour point overshoots, so at its goal a vehicle dithers within one
step (and the perturbation) of it, and comes that near at some pose of any window.

With sensing (`/vehicles/sensing`): an obstacle is discovered at the first pose at which some
vehicle senses it (M_l, eq. 13); a vehicle plans with an incomplete map at a step before its
arrival at which it knows fewer than all the obstacles.

`metrics.json` records the digests of the files it was computed from (`inputs`: run.mcap and
timing.json). `cached_metrics` reuses it only when it is whole (every field, of its type, this
VERSION, the same stuck rule), its inputs are the files now there, and it is itself what the
run's run.json recorded (pipelines.integrity); otherwise the metrics are computed again.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipelines.integrity import Entry, as_entry, digest_entry, read_recorded
from pipelines.read import LogHead, each_run, log_stream
from pipelines.vehicle_metrics import STUCK_PROGRESS, STUCK_WINDOW, StuckRule, VehicleTally
from troop.atomic import Digest, file_digest, write_atomically, write_json
from troop.log_contract import (
    COMPLETE,
    LOG_FILE,
    METRICS_FILE,
    OBSTACLE_POSES,
    POSES,
    SENSING,
    SHA256,
    SIZE,
    TIMING_FILE,
    VEHICLES_TABLE,
)

METRICS_TOPICS = (POSES, OBSTACLE_POSES, SENSING)  # what the metrics read of a log
DEFAULT_RULE = StuckRule()
VERSION = 2  # bump when a definition changes: aggregate recomputes older metrics.json files


def arrival_steps(distance: np.ndarray, tolerance: float | None) -> np.ndarray:
    """(K+1, m) distances to the goal -> (m,) first pose within tolerance, -1 if none."""
    if tolerance is None:
        return np.full(distance.shape[1], -1)
    near = distance <= tolerance
    return np.where(near.any(axis=0), near.argmax(axis=0), -1)


def run_metrics(log: LogHead, tally: VehicleTally, vehicles: pd.DataFrame) -> dict[str, Any]:
    """Run-level metrics: the run's identity, outcome and the per-vehicle columns summarised."""
    config, rule = log.config, tally.rule
    scenario = config.get("scenario", {})
    timing = log.timing or {}
    planner_ms = timing.get("planner_ms_per_step")
    arrivals = vehicles["steps_to_arrive"]
    discovered = tally.discovery_steps()
    return {
        "metrics_version": VERSION,
        "run": str(log.path.parent),
        "scenario": scenario.get("name"),
        "seed": config.get("seed"),
        "status": log.status,
        "reason": log.reason,
        "steps": tally.steps,
        "n_vehicles": len(vehicles),
        "arrived": int(vehicles["arrived"].sum()),
        "all_arrived": bool(vehicles["arrived"].all()),
        "success": bool(
            vehicles["arrived"].all()
            and vehicles["contacts"].sum() == 0
            and vehicles["steps_in_core"].sum() == 0
        ),
        "makespan": none_if_nan(arrivals.max()) if vehicles["arrived"].all() else None,
        "mean_steps_to_arrive": none_if_nan(arrivals.mean()),
        "mean_path_ratio": none_if_nan(vehicles["path_ratio"].mean()),
        "min_separation": none_if_nan(vehicles["min_separation"].min()),
        "steps_below_safe": int(vehicles["steps_below_safe"].sum()),
        "contacts": int(vehicles["contacts"].sum()),
        "min_clearance": none_if_nan(vehicles["min_clearance"].min()),
        "steps_in_core": int(vehicles["steps_in_core"].sum()),
        "mean_heading_change": none_if_nan(vehicles["mean_heading_change"].mean()),
        "stuck": int(vehicles["stuck"].sum()),
        "n_obstacles": len(log.world["obstacle_weights"]),
        "obstacles_discovered": None
        if discovered is None
        else sum(k is not None for k in discovered),
        "obstacle_discovery_steps": discovered,
        "steps_incomplete_map": int(vehicles["steps_incomplete_map"].sum()),
        "stuck_window": rule.window,
        "stuck_progress": rule.progress,
        "planner_ms_per_step": planner_ms if is_number(planner_ms) else None,
        "config": config,
    }


def is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def optional(check: Callable[[Any], bool]) -> Callable[[Any], bool]:
    return lambda value: value is None or check(value)


def is_text(value: Any) -> bool:
    return isinstance(value, str)


def is_flag(value: Any) -> bool:
    return isinstance(value, bool)


def is_object(value: Any) -> bool:
    return isinstance(value, dict)


def is_steps(value: Any) -> bool:
    """A list of poses (counts), None where there is none."""
    return isinstance(value, list) and all(optional(is_count)(v) for v in value)


FIELDS: dict[str, Callable[[Any], bool]] = {  # metrics.json: each field and the check of its type
    "metrics_version": is_count,
    "run": is_text,
    "scenario": optional(is_text),
    "seed": optional(is_count),
    "status": is_text,
    "reason": is_text,
    "steps": is_count,
    "n_vehicles": is_count,
    "arrived": is_count,
    "all_arrived": is_flag,
    "success": is_flag,
    "makespan": optional(is_number),
    "mean_steps_to_arrive": optional(is_number),
    "mean_path_ratio": optional(is_number),
    "min_separation": optional(is_number),
    "steps_below_safe": is_count,
    "contacts": is_count,
    "min_clearance": optional(is_number),
    "steps_in_core": is_count,
    "mean_heading_change": optional(is_number),
    "stuck": is_count,
    "n_obstacles": is_count,
    "obstacles_discovered": optional(is_count),
    "obstacle_discovery_steps": optional(is_steps),
    "steps_incomplete_map": is_count,
    "stuck_window": is_count,
    "stuck_progress": is_number,
    "planner_ms_per_step": optional(is_number),
    "config": is_object,
    "inputs": is_object,  # {file name: digest} of the log and timing.json it was computed from
}


def none_if_nan(value: float) -> float | None:
    return None if value is None or not np.isfinite(value) else float(value)


def metrics(path: str | Path, rule: StuckRule = DEFAULT_RULE) -> dict[str, Any]:
    """Compute and write the metrics of the run at `path` (run folder or run.mcap)."""
    with log_stream(path, METRICS_TOPICS) as (log, poses):
        tally = VehicleTally(log, rule)
        tally.add_all(poses)
    vehicles = tally.table()
    folder = log.path.parent
    summary = {**run_metrics(log, tally, vehicles), "inputs": inputs(log.path)}
    table = folder / VEHICLES_TABLE
    write_atomically(table.with_suffix(".parquet"), lambda p: vehicles.to_parquet(p, index=False))
    write_atomically(table.with_suffix(".csv"), lambda p: vehicles.to_csv(p, index=False))
    write_json(folder / METRICS_FILE, summary)
    return summary


def inputs(log: Path, found: Digest | None = None) -> dict[str, Entry]:
    """The digests of what metrics are computed from: the log and timing.json (if any)."""
    entries = {log.name: digest_entry(log) if found is None else as_entry(found)}
    timing = log.parent / TIMING_FILE
    if timing.is_file():
        entries[TIMING_FILE] = digest_entry(timing)
    return entries


def cached(
    folder: Path, rule: StuckRule = DEFAULT_RULE, log: Digest | None = None
) -> dict[str, Any] | None:
    """The run's metrics.json if it may be reused (see the module's doc), else None. `log`: the
    digest of its run.mcap, if already computed. Never raises on a bad file."""
    try:
        data = (folder / METRICS_FILE).read_bytes()
        summary = json.loads(data)
    except (OSError, ValueError, RecursionError):
        return None
    whole = isinstance(summary, dict) and all(
        name in summary and check(summary[name]) for name, check in FIELDS.items()
    )
    if not whole or summary["metrics_version"] != VERSION:
        return None
    if (summary["stuck_window"], summary["stuck_progress"]) != (rule.window, rule.progress):
        return None
    try:
        if summary["inputs"] != inputs(folder / LOG_FILE, log or file_digest(folder / LOG_FILE)):
            return None
    except OSError:
        return None
    recorded = read_recorded(folder)
    if recorded.exists and recorded.outputs is None:
        return None  # a run.json that verifies nothing: an older run, or a damaged one
    entry = (recorded.outputs or {}).get(METRICS_FILE)
    if entry is not None and entry != {SHA256: hashlib.sha256(data).hexdigest(), SIZE: len(data)}:
        return None  # metrics.json changed since its run finished
    return summary


def cached_metrics(
    folder: Path, rule: StuckRule = DEFAULT_RULE, log: Digest | None = None
) -> dict[str, Any]:
    """metrics.json when it may be reused (`cached`), else computed from the log and written."""
    summary = cached(folder, rule, log)
    return summary if summary is not None else metrics(folder, rule)


def positive(kind: type) -> Any:
    """An argparse type: a number of `kind` above 0."""

    def parse(text: str) -> Any:
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"expected a number above 0, got {text}")
        return value

    return parse


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.metrics",
        description="Write metrics.json and vehicles.parquet/.csv next to each run's log.",
    )
    parser.add_argument("paths", nargs="+", type=Path, help="run folders or run.mcap files")
    parser.add_argument("--stuck-window", type=positive(int), default=STUCK_WINDOW, help="steps")
    parser.add_argument(
        "--stuck-progress", type=positive(float), default=STUCK_PROGRESS, help="distance"
    )
    args = parser.parse_args(argv)
    rule = StuckRule(args.stuck_window, args.stuck_progress)

    def work(path: Path) -> str:
        summary = metrics(path, rule)
        status = summary["status"]
        if status != COMPLETE:
            status = f"{status} ({summary['reason']})"
        return (
            f"{summary['run']}: {status}, {summary['arrived']} of "
            f"{summary['n_vehicles']} arrived, success={summary['success']}"
        )

    return each_run("metrics", args.paths, work)


if __name__ == "__main__":
    sys.exit(main())
