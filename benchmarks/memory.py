"""Benchmark: the peak memory (RSS) of runs and of the metrics stage, beside the budget's
estimate, and the size of what they write per 1,000 vehicle-steps.

    python benchmarks/memory.py [--vehicles 10000] [--steps 200] [--groups 8]

Runs the CLI on `scenario=swarm` with the given troop for `--steps` steps under each recording
(nothing, run.mcap only, run.rrd only, the default: both and the metrics stage), then the
metrics stage alone (`python -m pipelines.metrics`) on the default run's log. Each command is a
child process; its peak is the ru_maxrss that os.wait4 reports for it. `vehicle-steps` counts
the poses logged: vehicles x (steps + 1).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from troop.app.budget import BASE, estimate
from troop.app.configs import compose_config

MODES = {
    "none": ["record=none"],
    "mcap only": ["record.rrd=false", "record.metrics=false"],
    "rrd only": ["record.mcap=false", "record.metrics=false"],
    "default": [],  # both files and the metrics stage
}


def peak(command: list[str]) -> tuple[float, float]:
    """(peak RSS in MB, wall seconds) of `command` run as a child process."""
    started = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    seconds = time.perf_counter() - started
    if status != 0:
        assert child.stderr is not None
        raise SystemExit(f"{' '.join(command)} failed:\n{child.stderr.read().decode()}")
    return usage.ru_maxrss / 1024, seconds  # ru_maxrss: kilobytes on Linux


def per_thousand(folder: Path, name: str, vehicle_steps: int) -> str:
    path = folder / name
    if not path.exists():
        return f"{'-':>18}"
    size = path.stat().st_size
    return f"{size / 1e6:>8.1f} MB {size / vehicle_steps * 1000 / 1e3:>6.1f} kB"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=int, default=10000)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--groups", type=int, default=8)
    args = parser.parse_args()
    troop = [
        "scenario=swarm",
        f"scenario.layout.n_vehicles={args.vehicles}",
        f"scenario.layout.n_groups={args.groups}",
        f"scenario.max_steps={args.steps}",
    ]
    vehicle_steps = args.vehicles * (args.steps + 1)
    print(f"swarm, {args.vehicles} vehicles x {args.steps} steps ({' '.join(troop)})")
    print(
        f"{'recording':<16} {'peak MB':>8} {'estimate MB':>11} {'wall s':>7} "
        f"{'run.mcap, per 1000':>21} {'run.rrd, per 1000':>21}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for mode, extra in MODES.items():
            folder = Path(tmp) / mode.replace(" ", "_")
            overrides = [*troop, *extra]
            rss, seconds = peak(
                [sys.executable, "-m", "troop.run", *overrides, f"hydra.run.dir={folder}"]
            )
            terms = estimate(compose_config(*overrides))
            guess = (BASE + sum(term.bytes for term in terms)) / 2**20
            print(
                f"{mode:<16} {rss:>8.0f} {guess:>11.0f} {seconds:>7.1f} "
                f"{per_thousand(folder, 'run.mcap', vehicle_steps):>21} "
                f"{per_thousand(folder, 'run.rrd', vehicle_steps):>21}"
            )
        rss, seconds = peak([sys.executable, "-m", "pipelines.metrics", str(Path(tmp) / "default")])
        print(f"{'metrics stage':<16} {rss:>8.0f} {'':>11} {seconds:>7.1f}")


if __name__ == "__main__":
    main()
