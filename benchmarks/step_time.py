"""Benchmark: ms per simulation step against the bare exponentials of the obstacle term, and the
cost of sensing and of moving obstacles against today's step at the same size.

    python benchmarks/step_time.py [--sizes 4 100 1000 10000] [--steps 20] [--repeats 5]
        [--planners paper orca ...]

Every row is the `swarm` scenario with neighbours on (N = 72 directions for a sampling
planner), timed as whole steps of the loop itself (`troop.core.loop.run_steps`: the world's
obstacles at step k, the sensor, the planner, motion, perturbation, safe distance, arrivals, the
smallest separation): the median of `--steps` steps after one warm-up step, best of `--repeats`
runs (a fresh scenario each), rows of one size and planner interleaved so that the machine's
load hits them alike. Beside it, the best time of `np.exp(x, out=buf)` over m*N*n float64 values
into a preallocated buffer (n obstacles): the floor any implementation of eq. (12) on the
contour must pay; `ratio` says how close it comes (for every planner against the same floor).
`vs today` is the row's step over today's (full knowledge, static obstacles) at the same size
with the same planner; `agent-steps/s` is vehicles per second of step. `--planners` names
options of the `planner` group (default: paper alone).
"""

from __future__ import annotations

import argparse
import itertools
import time
from dataclasses import dataclass

import numpy as np

from troop.app.configs import compose_config
from troop.config.schema import SampledPlannerConfig
from troop.core.loop import run_steps
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario

N_DIRECTIONS = 72
N_OBSTACLES = 8
MOVING_VEHICLES = 1000  # the size of the moving-obstacle rows
MOVING_OBSTACLES = 100


@dataclass(frozen=True)
class Row:
    """One line of the table: a world at a size, timed against `today` at the same size."""

    vehicles: int
    obstacles: int
    world: str  # what differs from today's step
    overrides: tuple[str, ...]  # the config overrides that make it so
    planner: str = "paper"  # the `planner` option

    def config_overrides(self) -> tuple[str, ...]:
        return (
            "scenario=swarm",
            f"scenario.layout.n_vehicles={self.vehicles}",
            f"scenario.layout.n_groups={min(4, self.vehicles)}",
            f"scenario.obstacles.count={self.obstacles}",
            *planner_overrides(self.planner),
            *self.overrides,
        )


def planner_overrides(planner: str) -> tuple[str, ...]:
    """The planner option, with N = 72 directions if it samples a contour."""
    sampled = isinstance(compose_config(f"planner={planner}").planner, SampledPlannerConfig)
    return (f"planner={planner}", *([f"planner.n_directions={N_DIRECTIONS}"] * sampled))


def step_ms(row: Row, steps: int) -> float:
    """Median ms per whole step of the loop over `steps` steps after one warm-up step."""
    config = compose_config(*row.config_overrides())
    scenario = build_scenario(config.scenario, config.seed)
    records = run_steps(config, scenario, make_planner(config.planner, scenario))
    stamps = [time.perf_counter() for _ in itertools.islice(records, steps + 2)]
    records.close()
    return 1e3 * float(np.median(np.diff(stamps)[1:]))


def bare_exp_ms(values: int, repeats: int = 7) -> float:
    """Best ms of np.exp over `values` float64 values into a warm preallocated buffer."""
    x = -np.random.default_rng(0).random(values) * 10.0
    out = np.empty_like(x)
    np.exp(x, out=out)
    best = np.inf
    for _ in range(repeats):
        started = time.perf_counter()
        np.exp(x, out=out)
        best = min(best, time.perf_counter() - started)
    return 1e3 * best


def groups(sizes: list[int], planner: str) -> list[list[Row]]:
    """Rows of `planner` timed together, today's step first in each group."""
    sensing = [
        [
            Row(m, N_OBSTACLES, "today", (), planner),
            Row(m, N_OBSTACLES, "sensing=local (shared, range 4)", ("sensing=local",), planner),
        ]
        for m in sizes
    ]
    moving = [
        Row(MOVING_VEHICLES, MOVING_OBSTACLES, "today", (), planner),
        Row(
            MOVING_VEHICLES,
            MOVING_OBSTACLES,
            "motion=constant_velocity",
            ("scenario.obstacles.motion=constant_velocity",),
            planner,
        ),
    ]
    return [*sensing, moving]


def best_ms(rows: list[Row], steps: int, repeats: int) -> list[float]:
    """Best over `repeats` of each row's step_ms, the rows interleaved."""
    best = [np.inf] * len(rows)
    for _ in range(repeats):
        best = [min(b, step_ms(row, steps)) for b, row in zip(best, rows, strict=True)]
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 100, 1000, 10000])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--planners", nargs="+", default=["paper"], help="planner options")
    args = parser.parse_args()
    print(
        f"{'vehicles':>9} {'ms/step':>9} {'bare exp ms':>12} {'ratio':>7} "
        f"{'obstacles':>9} {'vs today':>8} {'agent-steps/s':>13} {'planner':>8}  world"
    )
    for rows in (rows for planner in args.planners for rows in groups(args.sizes, planner)):
        times = best_ms(rows, args.steps, args.repeats)
        for row, step in zip(rows, times, strict=True):
            bare = bare_exp_ms(row.vehicles * N_DIRECTIONS * row.obstacles)
            print(
                f"{row.vehicles:>9} {step:>9.2f} {bare:>12.3f} {step / bare:>7.1f} "
                f"{row.obstacles:>9} {step / times[0]:>8.2f} {row.vehicles / step * 1e3:>13,.0f} "
                f"{row.planner:>8}  {row.world}",
                flush=True,
            )


if __name__ == "__main__":
    main()
