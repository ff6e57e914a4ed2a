"""Success of a large troop over seeds, judged pose block by pose block (memory bounded).

    python benchmarks/crowd_rates.py [--seeds 20] [--first 0] [override ...]
    python benchmarks/crowd_rates.py scenario.layout.n_vehicles=10000

Like `scenario_rates.py` (default overrides: scenario=crowd), but a run is never held whole:
every BLOCK poses are judged by troop.core.judge.judge and the verdicts are combined (arrivals
at the end, contacts and core entries summed, margins the smallest), so a 10,000-vehicle run
costs its planner's memory, not (K+1) x m x obstacles. One line per seed (with how often
scenario.core_guard moved a vehicle out of a core: where the shift alone would have entered
one), then the totals.
"""

from __future__ import annotations

from troop import kernels  # noqa: F401  (first, before numpy: it pins numpy's kernels)

# isort: split
import argparse
import time
from dataclasses import replace

import numpy as np

from troop.app.configs import compose_config
from troop.config.schema import Config
from troop.core.judge import judge
from troop.core.loop import RunTally, run_steps
from troop.core.planners import make_planner
from troop.core.planners.base import Planner, Wrapped
from troop.core.planners.crowding import CoreGuard
from troop.core.scenario import build_scenario

BLOCK = 100  # poses judged at once


def run_seed(config: Config, seed: int) -> dict[str, float]:
    """One seed's figures: steps, arrivals, contacts, core entries, margins, seconds."""
    started = time.perf_counter()
    config = replace(config, seed=seed)
    scenario = build_scenario(config.scenario, seed)
    tally, poses = RunTally(), []
    contacts = entries = 0
    separation = clearance = float("inf")
    never = np.full(scenario.n_vehicles, -1)
    planner = make_planner(config.planner, scenario)
    for record in run_steps(config, scenario, planner):
        tally.add(record)
        poses.append(record.positions)
        if len(poses) == BLOCK or record.costs is None:
            verdict = judge(scenario, np.stack(poses), never)  # arrivals: from the tally
            contacts += verdict.contacts
            entries += verdict.core_entries
            separation = min(separation, verdict.min_separation)
            clearance = min(clearance, verdict.min_core_clearance)
            poses = []
    arrived = int(np.sum(tally.arrival_step >= 0))
    return {
        "steps": tally.steps,
        "max_steps": scenario.max_steps,
        "vehicles": scenario.n_vehicles,
        "arrived": arrived,
        "contacts": contacts,
        "core_entries": entries,
        "min_separation": separation,
        "min_clearance": clearance,
        "success": arrived == scenario.n_vehicles and contacts == 0 and entries == 0,
        "guarded": guard_moves(planner),
        "seconds": time.perf_counter() - started,
    }


def guard_moves(planner: Planner) -> int:
    """How many vehicles the planner's core guard moved out of a core (0: no guard)."""
    while isinstance(planner, Wrapped):
        if isinstance(planner, CoreGuard):
            return planner.moved_out
        planner = planner.inner
    return 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="how many seeds")
    parser.add_argument("--first", type=int, default=0, help="the first seed")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides after scenario=crowd")
    args = parser.parse_args()
    overrides = ["scenario=crowd", *args.overrides]
    config = compose_config(*overrides)
    seeds = range(args.first, args.first + args.seeds)
    print(f"{' '.join(overrides)}: seeds {seeds.start}..{seeds.stop - 1}", flush=True)
    results = []
    for seed in seeds:
        r = run_seed(config, seed)
        results.append(r)
        print(
            f"  seed {seed}: {r['arrived']}/{r['vehicles']} arrived in {r['steps']} of "
            f"{r['max_steps']} steps, {r['contacts']} contact poses, {r['core_entries']} core "
            f"entries, separation >= {r['min_separation']:.3f}, clearance >= "
            f"{r['min_clearance']:.2f} widths, {r['guarded']} guard moves ({r['seconds']:.0f} s)",
            flush=True,
        )
    n = len(results)
    print(f"  success            {sum(r['success'] for r in results)} of {n}")
    print(f"  all arrived        {sum(r['arrived'] == r['vehicles'] for r in results)} of {n}")
    print(f"  runs with contacts {sum(r['contacts'] > 0 for r in results)} of {n}")
    print(f"  runs entering core {sum(r['core_entries'] > 0 for r in results)} of {n}")
    print(f"  smallest separation   {min(r['min_separation'] for r in results):.3f}")
    print(f"  smallest clearance    {min(r['min_clearance'] for r in results):.3f} widths")
    print(f"  steps per run         {max(r['steps'] for r in results)} at most")
    print(f"  runs the guard acted  {sum(r['guarded'] > 0 for r in results)} of {n}")


if __name__ == "__main__":
    main()
