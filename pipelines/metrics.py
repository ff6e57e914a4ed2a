"""Metrics of one run, from its log: `metrics.json` (run level) and `vehicles.parquet`/`.csv`.

    python -m pipelines.metrics RUN_FOLDER_OR_MCAP [...]

Definitions (README, "Metrics"): a vehicle arrives at the first pose within the goal tolerance;
its path length is the sum of its step lengths, its path ratio (arrived vehicles only) that over
the straight line from the start to the edge of the goal's tolerance disc; separations are to the
nearest other vehicle at each pose; clearances are distances to obstacle centres in units of their
widths, each obstacle where it is at that pose (moving obstacles: `/world/obstacle_poses`).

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from pipelines.integrity import Entry, as_entry, digest_entry, read_recorded
from pipelines.read import RunLog, each_run, read_run
from troop.atomic import Digest, file_digest, write_atomically, write_json
from troop.log_contract import (
    COMPLETE,
    LOG_FILE,
    METRICS_FILE,
    SHA256,
    SIZE,
    TIMING_FILE,
    VEHICLES_TABLE,
)

STUCK_WINDOW = 100  # steps
STUCK_PROGRESS = 1.0  # distance units
VERSION = 2  # bump when a definition changes: aggregate recomputes older metrics.json files
SLACK = 1e-9  # the safe-distance shift leaves pairs at safe_distance up to rounding


@dataclass(frozen=True)
class StuckRule:
    window: int = STUCK_WINDOW
    progress: float = STUCK_PROGRESS


def arrival_steps(distance: np.ndarray, tolerance: float | None) -> np.ndarray:
    """(K+1, m) distances to the goal -> (m,) first pose within tolerance, -1 if none."""
    if tolerance is None:
        return np.full(distance.shape[1], -1)
    near = distance <= tolerance
    return np.where(near.any(axis=0), near.argmax(axis=0), -1)


def nearest_neighbour(positions: np.ndarray) -> np.ndarray:
    """(K+1, m, 2) -> (K+1, m) distance to the nearest other vehicle (inf for a lone one)."""
    if positions.shape[1] < 2:
        return np.full(positions.shape[:2], np.inf)
    # asarray: no copy of the (m, 2) distances, only their type (a query of many points)
    return np.stack([np.asarray(cKDTree(p).query(p, k=2)[0])[:, 1] for p in positions])


CLEARANCE_GAPS = 1 << 21  # (pose, vehicle, obstacle) gaps per block: about 100 MiB of temporaries


def clearance(positions: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """(K+1, m, 2) positions, (K+1, n, 2) centres at each pose -> (K+1, m) distance to the
    nearest obstacle centre, in its widths v_i. Computed in blocks of poses, so that a long run
    among many obstacles never holds all its (K+1, m, n) gaps at once."""
    if centres.shape[1] == 0:
        return np.full(positions.shape[:2], np.inf)
    block = max(1, CLEARANCE_GAPS // (positions.shape[1] * centres.shape[1]))
    return np.concatenate(
        [
            nearest_core(positions[k : k + block], centres[k : k + block], widths)
            for k in range(0, len(positions), block)
        ]
    )


def nearest_core(positions: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """clearance for (b, m, 2) positions and (b, n, 2) centres -> (b, m)."""
    gap = positions[:, :, None, :] - centres[:, None, :, :]
    return (np.linalg.norm(gap, axis=-1) / widths).min(axis=-1)


def heading_change(headings: np.ndarray, moving_steps: np.ndarray) -> np.ndarray:
    """(K+1, m) headings -> (m,) mean |change| per step over each vehicle's moving steps."""
    turn = np.abs(np.angle(np.exp(1j * np.diff(headings, axis=0))))  # wrapped to [0, pi]
    counted = np.arange(len(turn))[:, None] < moving_steps[None, :]
    with np.errstate(invalid="ignore"):
        return np.where(counted, turn, 0.0).sum(axis=0) / moving_steps


def step_reach(log: RunLog) -> np.ndarray:
    """(m,) lambda_i (1 + f): how near its goal a vehicle's own steps bring it (f: the
    perturbation's fraction, 0 when it is off or not logged)."""
    perturbation = log.config.get("planner", {}).get("perturbation", {})
    fraction = perturbation.get("fraction", 0.0) if perturbation.get("enabled") else 0.0
    return log.world_array("vehicle_step") * (1.0 + fraction)


def stuck(
    distance: np.ndarray, arrived: np.ndarray, reach: np.ndarray | None, rule: StuckRule
) -> np.ndarray:
    """(K+1, m) distances -> (m,) away from the goal and < rule.progress closer over the last
    window. Away: not `arrived` with a goal tolerance (reach None); without one, farther than
    `reach` (m,) at every pose of the window.

    A run shorter than the window says nothing: no vehicle is stuck in it.
    """
    if len(distance) - 1 < rule.window:
        return np.zeros(distance.shape[1], dtype=bool)
    window = distance[-1 - rule.window :]
    away = ~arrived if reach is None else (window > reach).all(axis=0)
    return away & (window[0] - window[-1] < rule.progress)


def sensing_columns(log: RunLog, planned_steps: np.ndarray) -> dict[str, Any]:
    """Per vehicle: the obstacles it sensed itself, the first pose it sensed each (-1: never),
    and its steps planned with an incomplete map (of its first `planned_steps` (m,) steps)."""
    m, sensing = log.n_vehicles, log.sensing
    if sensing is None:  # full knowledge: every obstacle known at every step, none sensed
        return {
            "obstacles_sensed": np.full(m, np.nan),
            "first_sensed": [None] * m,
            "steps_incomplete_map": np.zeros(m, dtype=int),
        }
    first = sensing.first_sensed  # (m, n)
    n = sensing.known.shape[2]
    incomplete = sensing.known[:-1].sum(axis=2) < n  # (K, m)
    planned = np.arange(log.steps)[:, None] < planned_steps[None, :]
    return {
        "obstacles_sensed": (first >= 0).sum(axis=1),
        "first_sensed": first.tolist(),
        "steps_incomplete_map": (incomplete & planned).sum(axis=0),
    }


def discovery_steps(log: RunLog) -> list[int | None] | None:
    """Per obstacle, the first pose at which any vehicle sensed it (None: never); None without
    sensing."""
    if log.sensing is None:
        return None
    return [k if k >= 0 else None for k in log.sensing.discovered.tolist()]


def vehicle_table(log: RunLog, rule: StuckRule) -> pd.DataFrame:
    """One row per vehicle with every per-vehicle metric."""
    p, w = log.positions, log.world
    distance = np.linalg.norm(p - log.targets[None], axis=-1)
    arrival = arrival_steps(distance, w["goal_tolerance"])
    arrived = arrival >= 0
    moving = np.where(arrived, arrival, log.steps)
    path = np.linalg.norm(np.diff(p, axis=0), axis=-1).sum(axis=0)
    straight = np.maximum(distance[0] - (w["goal_tolerance"] or 0.0), 0.0)
    nearest = nearest_neighbour(p)
    clear = clearance(p, log.true_centres, log.world_array("obstacle_widths"))
    reach = None if w["goal_tolerance"] is not None else step_reach(log)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(arrived & (straight > 0), path / straight, np.nan)
    return pd.DataFrame(
        {
            "vehicle": np.arange(log.n_vehicles),
            "group": w["vehicle_group"],
            "goal": w["vehicle_goal"],
            "arrived": arrived,
            "steps_to_arrive": np.where(arrived, arrival, np.nan),
            "path_length": path,
            "straight_line": straight,
            "path_ratio": ratio,
            "final_distance": distance[-1],
            "min_separation": finite_or_nan(nearest.min(axis=0)),
            "steps_below_safe": (nearest < w["safe_distance"] - SLACK).sum(axis=0),
            "contacts": (nearest < 2 * w["vehicle_radius"]).sum(axis=0),
            "min_clearance": finite_or_nan(clear.min(axis=0)),
            "steps_in_core": (clear < w["core_radius"]).sum(axis=0),
            "mean_heading_change": heading_change(log.headings, moving),
            "stuck": stuck(distance, arrived, reach, rule),
            **sensing_columns(log, moving),
        }
    )


def finite_or_nan(values: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(values), values, np.nan)


def run_metrics(log: RunLog, vehicles: pd.DataFrame, rule: StuckRule) -> dict[str, Any]:
    """Run-level metrics: the run's identity, outcome and the per-vehicle columns summarised."""
    config = log.config
    scenario = config.get("scenario", {})
    timing = log.timing or {}
    planner_ms = timing.get("planner_ms_per_step")
    arrivals = vehicles["steps_to_arrive"]
    discovered = discovery_steps(log)
    return {
        "metrics_version": VERSION,
        "run": str(log.path.parent),
        "scenario": scenario.get("name"),
        "seed": config.get("seed"),
        "status": log.status,
        "reason": log.reason,
        "steps": log.steps,
        "n_vehicles": log.n_vehicles,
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


def metrics(path: str | Path, rule: StuckRule = StuckRule()) -> dict[str, Any]:
    """Compute and write the metrics of the run at `path` (run folder or run.mcap)."""
    log = read_run(path)
    vehicles = vehicle_table(log, rule)
    folder = log.path.parent
    summary = {**run_metrics(log, vehicles, rule), "inputs": inputs(log.path)}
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
    folder: Path, rule: StuckRule = StuckRule(), log: Digest | None = None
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
    folder: Path, rule: StuckRule = StuckRule(), log: Digest | None = None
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
