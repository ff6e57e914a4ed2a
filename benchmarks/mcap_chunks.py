"""Benchmark: how many steps, and how many seconds of a run, one chunk of run.mcap holds.

    python benchmarks/mcap_chunks.py [--sizes 1 4 100 1000] [--steps 3000] [--costs first none]

A run killed by SIGKILL or a power cut loses what was not yet written: at most the chunk being
filled (mcap's Writer writes a chunk once it holds 1 MiB of uncompressed records). For each troop
size (swarm scenario, no goal tolerance so every run takes its max_steps, the default recording:
run.mcap and run.rrd) it runs the CLI, watches run.mcap grow (each growth is a chunk written)
and prints the median steps per chunk (from the chunk index) and the median wall seconds between
two chunks, for the cost vectors of the first 8 vehicles (the default) and of none.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

COSTS = {"first": [], "none": ["record.costs.vehicles=listed", "record.costs.listed=[]"]}


def measure(m: int, steps: int, costs: str, folder: Path) -> tuple[float, float, int]:
    """(median steps per chunk, median seconds between chunks, chunks) of one run."""
    command = [
        sys.executable,
        "-m",
        "troop.run",
        "scenario=swarm",
        f"scenario.layout.n_vehicles={m}",
        f"scenario.layout.n_groups={min(m, 4)}",
        "scenario.goal_tolerance=null",
        f"scenario.max_steps={steps}",
        "record.metrics=false",
        *COSTS[costs],
        f"hydra.run.dir={folder}",
    ]
    log = folder / "run.mcap"
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    samples = []  # (wall time, size of run.mcap)
    while process.poll() is None:
        samples.append((time.perf_counter(), log.stat().st_size if log.exists() else 0))
        time.sleep(0.002)
    assert process.returncode == 0, command
    with log.open("rb") as file:
        summary = make_reader(file).get_summary()
    assert summary is not None
    dt_ns = 0.1e9
    chunks = summary.chunk_indexes
    spans = [(c.message_end_time - c.message_start_time) / dt_ns + 1 for c in chunks]
    # when each chunk was on disk: the first sample that holds all of it
    written = [
        next((t for t, size in samples if size >= c.chunk_start_offset + c.chunk_length), None)
        for c in chunks[:-1]  # the last one is written when the run ends
    ]
    times = [t for t in written if t is not None]
    gaps = [b - a for a, b in itertools.pairwise(times)] or [float("nan")]
    inner = spans[1:-1] or spans  # the first holds the map, the last is cut by the end
    return statistics.median(inner), statistics.median(gaps), len(spans)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 4, 100, 1000])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--costs", nargs="+", default=list(COSTS), choices=list(COSTS))
    args = parser.parse_args()
    head = f"{'vehicles':>8} {'costs':>6} {'steps':>6} {'chunks':>6}"
    print(f"{head} {'steps/chunk':>12} {'s/chunk':>8}")
    for costs in args.costs:
        for m in args.sizes:
            with tempfile.TemporaryDirectory() as tmp:
                per_chunk, seconds, chunks = measure(m, args.steps, costs, Path(tmp) / "run")
            print(
                f"{m:>8} {costs:>6} {args.steps:>6} {chunks:>6} {per_chunk:>12.0f} {seconds:>8.2f}"
            )


if __name__ == "__main__":
    main()
