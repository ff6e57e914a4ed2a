"""Benchmark: the same sweep of two_groups with the basic, the joblib and the batched launcher.

    python benchmarks/sweep_launchers.py [--runs 40] [--worlds 256] [--worlds-only] [override ...]

Prints, for the default recording and for record=none, each launcher's wall time and per-run
overhead (the core-seconds a sweep spends outside its runs' own wall time, `run.json`; for the
batched launcher, whose runs overlap, its wall time per run), and the
speed-up of joblib and batched over basic (targets: batched >= 10x with the default recording,
>= 30x with record=none). First, the batched simulator alone (troop.core.worlds, no Hydra, no
recording): agent-steps per second at 4 vehicles x `--worlds` worlds of two_groups, counting
the batch's steps and then with every world's StepRecords split off, against twice VMAS's
figure for 4 agents x 256 worlds on CPU (about 180,000 agent-steps/s here).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

LAUNCHERS = {
    "basic": [],
    "joblib": ["hydra/launcher=joblib"],
    "batched": ["hydra/launcher=batched"],
}
RECORDINGS = {"default recording": [], "record=none": ["record=none"]}
TARGETS = {"default recording": 10.0, "record=none": 30.0}
VMAS = 180_000.0  # agent-steps/s, 4 agents x 256 worlds on this machine's CPU (the brief's)


def timed_sweep(folder: Path, runs: int, extra: list[str], overrides: list[str]) -> float:
    command = [sys.executable, "-m", "troop.run", "-m", f"seed=range(0,{runs})", *overrides]
    started = time.perf_counter()
    subprocess.run([*command, *extra, f"hydra.sweep.dir={folder}"], capture_output=True)
    return time.perf_counter() - started


def in_run_seconds(folder: Path) -> float:
    return sum(json.loads(p.read_text())["wall_seconds"] for p in folder.glob("*/run.json"))


def launchers(runs: int, overrides: list[str]) -> None:
    cores = os.cpu_count() or 1
    for recording, extra in RECORDINGS.items():
        walls = {}
        with tempfile.TemporaryDirectory() as tmp:
            for name, launcher in LAUNCHERS.items():
                folder = Path(tmp) / name
                walls[name] = timed_sweep(folder, runs, [*launcher, *extra], overrides)
                workers = cores if name == "joblib" else 1
                overhead = (walls[name] * workers - in_run_seconds(folder)) / runs
                done = len(list(folder.glob("*/run.json")))
                about = f"overhead {overhead:.3f} core-s per run ({workers} worker(s))"
                if name == "batched":  # its runs' walls overlap: each spans much of the batch
                    about = f"{walls[name] / runs:.3f} s per run, all in one process"
                print(
                    f"{recording:>17} {name:>7}: {walls[name]:6.1f} s for {runs} runs "
                    f"({done} complete), {about}"
                )
        for name in ("joblib", "batched"):
            target = f" (target {TARGETS[recording]:.0f}x)" if name == "batched" else ""
            print(
                f"{recording:>17} {name} speed-up over basic: "
                f"{walls['basic'] / walls[name]:.2f}x{target} on {cores} cores"
            )


def worlds_rate(worlds: int) -> None:
    """Agent-steps per second of troop.core.worlds over `worlds` seeds of two_groups: the
    batch's steps alone (as VMAS's figure counts its batched steps), then with every world's
    StepRecords split off at every pose (what the launcher's recorders take)."""
    from troop.app.configs import compose_config
    from troop.core.planners import make_planner
    from troop.core.planners.contour import ContourPlanner
    from troop.core.scenario import build_scenario
    from troop.core.seeding import stream
    from troop.core.worlds import simulate_worlds

    config = compose_config("scenario=two_groups")
    configs = [replace(config, seed=s) for s in range(worlds)]
    scenarios = [build_scenario(c.scenario, c.seed) for c in configs]
    planner = make_planner(configs[0].planner, scenarios[0])
    assert isinstance(planner, ContourPlanner)
    for split in (False, True):
        rngs = [stream(c.seed, "perturbation") for c in configs]
        started, agent_steps = time.perf_counter(), 0
        for pose in simulate_worlds(scenarios, planner, rngs):
            agent_steps += pose.agents
            if split:
                pose.records()
        rate = agent_steps / (time.perf_counter() - started)
        what = "with per-world records" if split else "batch steps alone"
        print(
            f"worlds, {what}: {rate:,.0f} agent-steps/s at 4 vehicles x {worlds} worlds of "
            f"two_groups ({rate / VMAS:.2f}x VMAS's ~{VMAS:,.0f} for 4 agents x 256 worlds; "
            "target 2x)"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--worlds", type=int, default=256)
    parser.add_argument("--worlds-only", action="store_true", help="the simulator's lines only")
    parser.add_argument("overrides", nargs="*", default=["scenario=two_groups"])
    args = parser.parse_args()
    worlds_rate(args.worlds)
    if not args.worlds_only:
        launchers(args.runs, args.overrides)


if __name__ == "__main__":
    main()
