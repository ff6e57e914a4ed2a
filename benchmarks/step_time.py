"""Benchmark: ms per simulation step against the bare exponentials of the obstacle term, and the
cost of sensing, of moving obstacles, of dense obstacles and of float32 against today's step at
the same size, on one core.

    python benchmarks/step_time.py [--sizes 4 100 1000 10000] [--steps 20] [--repeats 5]
        [--planners paper orca ...] [--today-only]

Every row is the `swarm` scenario with neighbours on (N = 72 directions for a sampling
planner), timed as whole steps of the loop itself (`troop.core.loop.run_steps`: the world's
obstacles at step k, the sensor, the planner, motion, perturbation, safe distance, arrivals, the
smallest separation): the median of `--steps` steps after one warm-up step, best of `--repeats`
runs (a fresh scenario each), rows of one size and planner interleaved so that the machine's
load hits them alike. Beside it, the best time of `np.exp(x, out=buf)` over m*N*n float64 values
into a preallocated buffer (n obstacles): the floor any implementation of eq. (12) on the
contour must pay; `ratio` says how close it comes (for every planner against the same floor).
`vs today` is the row's step over today's (full knowledge, static obstacles) at the same size
with the same planner; `agent-steps/s` is vehicles per second of step. `peaks/veh` counts the
peaks a sampling planner actually evaluates per vehicle (obstacles kept by the cutoff plus
neighbour pairs, at the last timed step), `evaluated` is the bare exponentials of those
peaks times N in the precision used (float32 for neighbours, and for obstacles with
`planner.precision=float32`), `eval ratio` the step over it. `--planners` names options of the
`planner` group (default: paper alone). BLAS runs on one thread (OPENBLAS_NUM_THREADS=1 unless
set): the targets are per core.

The 3-D rows (`scenario.dimensions=3`, a sampling planner) are `aerial`'s world grown to the
size: the troop in a vertical grid 2 apart at the workspace's near side, its two groups
crossing to the far corners at swapped heights, the obstacles as balls in the band between,
N = 72 and N = 200 directions on the sphere (their floor counts their N).
"""

from __future__ import annotations

from troop import kernels  # noqa: F401  (first, before numpy: it pins numpy's kernels)

# isort: split
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core; before numpy loads OpenBLAS

import argparse
import itertools
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from troop.app.configs import compose_config
from troop.config.schema import (
    BoxConfig,
    Config,
    ContourPlannerConfig,
    Precision,
    SampledPlannerConfig,
    ScenarioConfig,
)
from troop.core.loop import run_steps
from troop.core.planners import make_planner
from troop.core.planners.contour import neighbour_pairs
from troop.core.scenario import build_scenario
from troop.core.state import StepRecord

N_DIRECTIONS = 72
N_OBSTACLES = 8
MOVING_VEHICLES = 1000  # the size of the moving-obstacle rows
MOVING_OBSTACLES = 100
EXP_VALUES = 1 << 23  # the largest buffer the bare exponential is timed over (64 MiB)
AREA_PER_OBSTACLE = 100.0  # the dense rows: one obstacle per 100 square units of workspace


@dataclass(frozen=True)
class Row:
    """One line of the table: a world at a size, timed against `today` at the same size."""

    vehicles: int
    obstacles: int
    world: str  # what differs from today's step
    overrides: tuple[str, ...]  # the config overrides that make it so
    planner: str = "paper"  # the `planner` option
    dims: int = 2  # 3: aerial's world at this size (`aerial_scenario`)
    directions: int = N_DIRECTIONS  # N, if the planner samples a contour

    def config_overrides(self) -> tuple[str, ...]:
        world: tuple[str, ...] = ("scenario=aerial",)
        if self.dims == 2:
            n = self.vehicles
            world = ("scenario=swarm", f"scenario.layout.n_vehicles={n}")
            world += (f"scenario.layout.n_groups={min(4, n)}",)
        return (
            *world,
            f"scenario.obstacles.count={self.obstacles}",
            *planner_overrides(self.planner, self.directions),
            *self.overrides,
        )

    def config(self) -> Config:
        config = compose_config(*self.config_overrides())
        if self.dims == 2:
            return config
        return replace(config, scenario=aerial_scenario(config.scenario, self.vehicles))


def planner_overrides(planner: str, directions: int = N_DIRECTIONS) -> tuple[str, ...]:
    """The planner option, with N directions if it samples a contour."""
    sampled = isinstance(compose_config(f"planner={planner}").planner, SampledPlannerConfig)
    return (f"planner={planner}", *([f"planner.n_directions={directions}"] * sampled))


def aerial_scenario(aerial: ScenarioConfig, m: int) -> ScenarioConfig:
    """`aerial` grown to m drones (its workspace at least): starts on a vertical grid 2 apart
    (x across, z up) 3 in from the near side (y), group i % 2 bound for the far corner at the
    other group's side and height; the obstacles' band between spans the width and height."""
    cols = math.ceil(math.sqrt(m))
    half = max(15.0, cols + 5.0)  # the grid and a margin of 5 each side, at least aerial's
    top = max(16.0, 2.0 * cols + 4.0)
    i = np.arange(m)
    x, z = 2.0 * (i % cols) - (cols - 1.0), 2.0 + 2.0 * (i // cols)
    starts = np.stack([x, np.full(m, -half + 3.0), z], axis=1)
    goals = [[half - 5.0, half - 5.0, top - 2.0], [-half + 5.0, half - 5.0, 2.0]]
    region = BoxConfig([-half, -half + 6.0, 1.0], [half, half - 8.0, top - 1.0])
    return replace(
        aerial,
        workspace=BoxConfig([-half, -half, 0.0], [half, half, top]),
        starts=starts.tolist(),
        goals=goals,
        vehicle_goal=(i % 2).tolist(),
        obstacles=replace(aerial.obstacles, region=region),
    )


@dataclass(frozen=True)
class Timing:
    """A row's median step and the peaks it evaluated (at its last step)."""

    ms: float
    obstacle_peaks: float  # (vehicle, obstacle) pairs kept by the cutoff
    neighbour_peaks: float  # (vehicle, neighbour) pairs
    single: bool  # obstacles in float32 (planner.precision=float32)
    directions: int  # N (the peaks' exponentials per pair)


def step_ms(row: Row, steps: int) -> Timing:
    """Median ms per whole step of the loop over `steps` steps after one warm-up step, and the
    peaks evaluated at the last of them (counted after the clock stops: counting between steps
    slowed the steps, by 10x at 100,000 vehicles)."""
    config = row.config()
    scenario = build_scenario(config.scenario, config.seed)
    records = run_steps(config, scenario, make_planner(config.planner, scenario))
    stamps: list[float] = []
    kept: list[StepRecord] = []  # the latest record only
    for record in itertools.islice(records, steps + 2):
        stamps.append(time.perf_counter())
        kept[:] = [record]
    records.close()
    single = getattr(config.planner, "precision", Precision.float64) is Precision.float32
    ms = 1e3 * float(np.median(np.diff(stamps)[1:]))
    return Timing(ms, *evaluated_peaks(kept[0], config.planner), single, row.directions)


def evaluated_peaks(record: StepRecord, planner: object) -> tuple[int, int]:
    """(obstacle, neighbour) peaks a sampling planner evaluates at this step (0, 0 otherwise)."""
    if not isinstance(planner, SampledPlannerConfig) or record.perception is None:
        return 0, 0
    positions, perception = record.positions, record.perception
    r = planner.contour_radius
    owner, _ = perception.obstacles.within(positions, r, planner.obstacle_cutoff)
    if not isinstance(planner, ContourPlannerConfig) or planner.w_neighbour == 0.0:
        return len(owner), 0
    reach = r + planner.neighbour_cutoff * planner.neighbour_width
    pairs = neighbour_pairs(positions, record.state.predicted, reach, perception.neighbour_range)
    return len(owner), len(pairs)


def bare_exp_ms(values: int, repeats: int = 7, dtype: type = np.float64) -> float:
    """Best ms of np.exp over `values` values into a warm preallocated buffer (timed over at
    most EXP_VALUES of them and scaled: exp's cost is linear, the buffer stays small)."""
    if values > EXP_VALUES:
        return bare_exp_ms(EXP_VALUES, repeats, dtype) * values / EXP_VALUES
    x = (-np.random.default_rng(0).random(values) * 10.0).astype(dtype)
    out = np.empty_like(x)
    np.exp(x, out=out)
    best = np.inf
    for _ in range(repeats):
        started = time.perf_counter()
        np.exp(x, out=out)
        best = min(best, time.perf_counter() - started)
    return 1e3 * best


def evaluated_ms(timing: Timing) -> float:
    """The bare exponentials of the peaks a step evaluated, in the precision it used."""
    obstacles = round(timing.obstacle_peaks * timing.directions)
    neighbours = round(timing.neighbour_peaks * timing.directions)
    if obstacles + neighbours == 0:
        return np.nan  # nothing evaluated (not a sampling planner)
    single = np.float32 if timing.single else np.float64
    return bare_exp_ms(obstacles, dtype=single) + bare_exp_ms(neighbours, dtype=np.float32)


def dense_obstacles(vehicles: int) -> int:
    """One obstacle per AREA_PER_OBSTACLE of the swarm's workspace at this size."""
    config = compose_config(*Row(vehicles, N_OBSTACLES, "", ()).config_overrides())
    workspace = build_scenario(config.scenario, config.seed).world.workspace
    return max(1, round(float(np.prod(workspace.upper - workspace.lower)) / AREA_PER_OBSTACLE))


def groups(sizes: list[int], planner: str, today_only: bool) -> list[list[Row]]:
    """Rows of `planner` timed together, today's step first in each group (only it, and no
    moving-obstacle rows, with `today_only`)."""
    if today_only:
        return [[Row(m, N_OBSTACLES, "today", (), planner)] for m in sizes]
    contour = isinstance(compose_config(f"planner={planner}").planner, ContourPlannerConfig)
    single = ("planner.precision=float32",)
    sensing = [
        [
            Row(m, N_OBSTACLES, "today", (), planner),
            Row(m, N_OBSTACLES, "sensing=local (shared, range 4)", ("sensing=local",), planner),
            *([Row(m, N_OBSTACLES, "planner.precision=float32", single, planner)] * contour),
        ]
        for m in sizes
    ]
    spread = ("scenario.obstacles.gap=null",)  # placed without a gap, as in open_field
    dense = [
        [
            Row(m, dense_obstacles(m), "1 obstacle per 100 sq. units (gap=null)", spread, planner),
            *(
                [Row(m, dense_obstacles(m), "dense, float32", (*spread, *single), planner)]
                * contour
            ),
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
    space = [
        [
            Row(m, N_OBSTACLES, "today", (), planner),
            *(
                Row(m, N_OBSTACLES, f"3-D (aerial grown), N = {n}", (), planner, 3, n)
                for n in (N_DIRECTIONS, 200)
            ),
        ]
        for m in sizes
        if isinstance(compose_config(f"planner={planner}").planner, SampledPlannerConfig)
    ]
    return [*sensing, *dense, moving, *space]


def best_ms(rows: list[Row], steps: int, repeats: int) -> list[Timing]:
    """Best over `repeats` of each row's step_ms, the rows interleaved."""
    best: list[Timing | None] = [None] * len(rows)
    for _ in range(repeats):
        timings = [step_ms(row, steps) for row in rows]
        best = [t if b is None or t.ms < b.ms else b for b, t in zip(best, timings, strict=True)]
    return [b for b in best if b is not None]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 100, 1000, 10000])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--planners", nargs="+", default=["paper"], help="planner options")
    parser.add_argument("--today-only", action="store_true", help="only today's rows")
    args = parser.parse_args()
    print(
        f"{'vehicles':>9} {'ms/step':>9} {'bare exp ms':>12} {'ratio':>7} "
        f"{'obstacles':>9} {'vs today':>8} {'agent-steps/s':>13} {'peaks/veh':>9} "
        f"{'evaluated':>9} {'eval ratio':>10} {'planner':>8}  world"
    )
    planners = args.planners
    for rows in (rows for p in planners for rows in groups(args.sizes, p, args.today_only)):
        times = best_ms(rows, args.steps, args.repeats)
        for row, timing in zip(rows, times, strict=True):
            step = timing.ms
            bare = bare_exp_ms(row.vehicles * row.directions * row.obstacles)
            peaks = (timing.obstacle_peaks + timing.neighbour_peaks) / row.vehicles
            floor = evaluated_ms(timing)
            print(
                f"{row.vehicles:>9} {step:>9.2f} {bare:>12.3f} {step / bare:>7.1f} "
                f"{row.obstacles:>9} {step / times[0].ms:>8.2f} "
                f"{row.vehicles / step * 1e3:>13,.0f} {peaks:>9.2f} {floor:>9.3f} "
                f"{step / floor:>10.1f} {row.planner:>8}  {row.world}",
                flush=True,
            )


if __name__ == "__main__":
    main()
