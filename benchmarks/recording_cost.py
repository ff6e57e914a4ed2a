"""Benchmark: a run's wall time with recording on versus off, and the size of what it writes.

    python benchmarks/recording_cost.py [--repeats 3]

For two_groups (seed 3) and a 1000-vehicle swarm of 200 steps, runs the CLI with nothing
recorded (`record=none`), only run.rrd, only run.mcap, both, and both with the metrics stage (the
default), and prints the median wall time of each, its ratio to `record=none`, and file sizes.
First, in-process, the pieces a run pays per recording: the header's obstacle map (two_groups,
`record.map_cells` cells a side) and one step's pose and cost-vector messages of run.mcap at 4
and 1000 vehicles (N = 72), best of `--repeats` timings of many calls. Last, per scenario, the
metrics stage in-process on the run.mcap of its `mcap only` run (`pipelines.metrics.metrics`,
best of `--repeats`: what a run pays for it beside the process's start).
"""

from __future__ import annotations

from troop import kernels  # noqa: F401  (first, before numpy: it pins numpy's kernels)

# isort: split
import argparse
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

SCENARIOS = {
    "two_groups": ["scenario=two_groups", "seed=3"],
    "swarm 1000 x 200": ["scenario=swarm", "scenario.max_steps=200"],
}
MODES = {  # the metrics stage is off in all four: it is timed on its own line
    "none": ["record=none"],
    "rrd only": ["record.mcap=false", "record.metrics=false"],
    "mcap only": ["record.rrd=false", "record.metrics=false"],
    "mcap + rrd": ["record.metrics=false"],
    "+ metrics": [],  # the default: both files and the metrics stage
}


def wall(overrides: list[str], folder: Path) -> float:
    started = time.perf_counter()
    command = [sys.executable, "-m", "troop.run", *overrides, f"hydra.run.dir={folder}"]
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - started


def size(folder: Path, name: str) -> str:
    path = folder / name
    return f"{path.stat().st_size / 1e6:.1f} MB" if path.exists() else "-"


def best_us(call: Callable[[], object], calls: int, repeats: int) -> float:
    return min(timeit.repeat(call, number=calls, repeat=repeats)) / calls * 1e6


def pieces(repeats: int) -> None:
    from google.protobuf.timestamp_pb2 import Timestamp

    from troop.app.configs import compose_config
    from troop.core.loop import run_steps
    from troop.core.planners import make_planner
    from troop.core.scenario import build_scenario
    from troop.core.world import map_grid, obstacle_map
    from troop.record.mcap.messages import cost_bytes, pose_bytes

    config = compose_config("scenario=two_groups", "seed=3")
    scenario = build_scenario(config.scenario, config.seed)
    points, _ = map_grid(scenario.world.workspace, config.record.map_cells)
    field = partial(obstacle_map, points, scenario.world.obstacles, config.planner.obstacle_combine)
    cells = config.record.map_cells
    print(f"obstacle map, {cells} x {cells} cells: {best_us(field, 10, repeats) / 1e3:.1f} ms")
    for overrides in (["scenario=two_groups"], ["scenario=swarm", "scenario.max_steps=1"]):
        config = compose_config(*overrides)
        scenario = build_scenario(config.scenario, config.seed)
        planner = make_planner(config.planner, scenario)
        step = next(run_steps(config, scenario, planner))
        stamp, vehicles = Timestamp(seconds=1), np.arange(scenario.n_vehicles)
        poses = best_us(partial(pose_bytes, stamp, step), 500, repeats)
        costs = best_us(partial(cost_bytes, stamp, step, vehicles), 500, repeats)
        print(
            f"run.mcap at {scenario.n_vehicles} vehicles: a pose message {poses:.0f} us, "
            f"the cost vectors of every vehicle {costs:.0f} us"
        )


def metrics_ms(folder: Path, repeats: int) -> float:
    """The best of `repeats` wall times of the metrics stage on the run at `folder`, in ms."""
    from pipelines.metrics import metrics

    return min(timeit.repeat(partial(metrics, folder), number=1, repeat=repeats)) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    pieces(args.repeats)
    header = f"{'scenario':<18} {'recording':<11} {'wall s':>7} {'ratio':>6}"
    print(f"{header} {'run.rrd':>9} {'run.mcap':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        for scenario, overrides in SCENARIOS.items():
            base = None
            for mode, extra in MODES.items():
                folders = [
                    Path(tmp) / f"{scenario}-{mode}-{i}".replace(" ", "_")
                    for i in range(args.repeats)
                ]
                median = statistics.median(wall(overrides + extra, f) for f in folders)
                base = base or median
                print(
                    f"{scenario:<18} {mode:<11} {median:>7.2f} {median / base:>6.2f} "
                    f"{size(folders[0], 'run.rrd'):>9} {size(folders[0], 'run.mcap'):>9}"
                )
            logged = Path(tmp) / f"{scenario}-mcap_only-0".replace(" ", "_")
            stage = metrics_ms(logged, args.repeats)
            print(f"{scenario:<18} metrics stage in-process: {stage:.1f} ms")


if __name__ == "__main__":
    main()
