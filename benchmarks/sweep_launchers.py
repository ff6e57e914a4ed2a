"""Benchmark: the same sweep of two_groups runs with the basic and the joblib launcher.

    python benchmarks/sweep_launchers.py [--runs 40] [override ...]

Prints each launcher's wall time, the speed-up of joblib over basic, and each launcher's per-run
overhead: the core-seconds a sweep spends outside its runs' own wall time (`run.json`), per run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LAUNCHERS = {"basic": [], "joblib": ["hydra/launcher=joblib"]}


def timed_sweep(folder: Path, runs: int, extra: list[str], overrides: list[str]) -> float:
    command = [sys.executable, "-m", "troop.run", "-m", f"seed=range(0,{runs})", *overrides]
    started = time.perf_counter()
    subprocess.run([*command, *extra, f"hydra.sweep.dir={folder}"], check=True, capture_output=True)
    return time.perf_counter() - started


def in_run_seconds(folder: Path) -> float:
    return sum(json.loads(p.read_text())["wall_seconds"] for p in folder.glob("*/run.json"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("overrides", nargs="*", default=["scenario=two_groups"])
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    walls = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, extra in LAUNCHERS.items():
            folder = Path(tmp) / name
            walls[name] = timed_sweep(folder, args.runs, extra, args.overrides)
            workers = 1 if name == "basic" else cores
            overhead = (walls[name] * workers - in_run_seconds(folder)) / args.runs
            print(
                f"{name:>7}: {walls[name]:6.1f} s for {args.runs} runs, "
                f"overhead {overhead:.2f} core-s per run ({workers} worker(s))"
            )
    print(f"joblib speed-up over basic: {walls['basic'] / walls['joblib']:.2f}x on {cores} cores")


if __name__ == "__main__":
    main()
