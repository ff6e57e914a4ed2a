"""Benchmark: a run's wall time with recording on versus off, and the size of what it writes.

    python benchmarks/recording_cost.py [--repeats 3]

For two_groups (seed 3) and a 1000-vehicle swarm of 200 steps, runs the CLI with nothing
recorded (`record=none`), only run.rrd, only run.mcap, both, and both with the metrics stage (the
default), and prints the median wall time of each, its ratio to `record=none`, and file sizes.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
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


if __name__ == "__main__":
    main()
