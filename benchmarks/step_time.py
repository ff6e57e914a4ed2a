"""Benchmark: ms per simulation step against the bare exponentials of the obstacle term.

    python benchmarks/step_time.py [--sizes 4 100 1000 10000] [--steps 20]

For each troop size m (swarm scenario, N = 72 directions, 8 obstacles, neighbours on) it takes
the median time of whole steps (planner + motion + perturbation + safe distance) and, beside it,
the best time of `np.exp(x, out=buf)` over m*N*8 float64 values into a preallocated buffer: the
floor any implementation of eq. (12) on the contour must pay. The ratio says how close it comes.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from troop.app.configs import compose_config
from troop.core.loop import advance, initial_state, mark_arrivals
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.seeding import stream
from troop.core.sensing import exact

N_DIRECTIONS = 72
N_OBSTACLES = 8


def step_ms(m: int, steps: int) -> float:
    """Median ms per step over `steps` steps after one warm-up step."""
    config = compose_config(
        "scenario=swarm",
        f"scenario.layout.n_vehicles={m}",
        f"scenario.layout.n_groups={min(4, m)}",
        f"scenario.obstacles.count={N_OBSTACLES}",
        f"planner.n_directions={N_DIRECTIONS}",
    )
    scenario = build_scenario(config.scenario, seed=0)
    planner = make_planner(config.planner)
    rng = stream(0, "perturbation")
    state = initial_state(scenario)
    obstacles = scenario.world.obstacles_at(0)
    times = []
    for k in range(steps + 1):
        started = time.perf_counter()
        plan = planner.plan(state.positions, state.predicted, scenario.targets, exact(obstacles))
        state = advance(state, plan, scenario, planner.perturbation, rng)
        state = mark_arrivals(state, scenario, k + 1)
        times.append(time.perf_counter() - started)
    return 1e3 * float(np.median(times[1:]))


def bare_exp_ms(m: int, repeats: int = 7) -> float:
    """Best ms of np.exp over m*N*8 float64 values into a warm preallocated buffer."""
    x = -np.random.default_rng(0).random(m * N_DIRECTIONS * N_OBSTACLES) * 10.0
    out = np.empty_like(x)
    np.exp(x, out=out)
    best = np.inf
    for _ in range(repeats):
        started = time.perf_counter()
        np.exp(x, out=out)
        best = min(best, time.perf_counter() - started)
    return 1e3 * best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 100, 1000, 10000])
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args()
    print(f"{'vehicles':>9} {'ms/step':>9} {'bare exp ms':>12} {'ratio':>7}")
    for m in args.sizes:
        step, bare = step_ms(m, args.steps), bare_exp_ms(m)
        print(f"{m:>9} {step:>9.2f} {bare:>12.3f} {step / bare:>7.1f}")


if __name__ == "__main__":
    main()
