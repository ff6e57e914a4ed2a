"""Benchmark: IR-SIM's own ORCA behaviour against troop's planner=orca on the same workload,
in agent-steps per second.

    python benchmarks/irsim_orca.py [--sizes 4 100 400 1000] [--steps 200] [--repeats 3]

The workload is the classic ORCA circle: m agents evenly on a circle of radius
max(16, m / (2 pi)) (at least one unit of arc each), every goal the antipode, no obstacles,
1.5 units/s (lambda = 0.15 per dt = 0.1 s), agent radius 0.4 (IR-SIM: a 0.25 circle plus
safe_radius 0.15; troop: planner.radius), RVO2's parameters equal on both sides (neighbour
distance 15, 10 neighbours, time horizons 5 s). Nobody arrives within 200 steps (the diameter
is at least 32 units, 30 of them covered), so both sides step all m agents throughout.

Timed: `--steps` whole steps after one warm-up step, best of `--repeats` (the two sides
interleaved). IR-SIM: `env.step()` of an environment made with display=False (its kinematics,
collision checks and the `orca` group behaviour, which drives pyrvo: IR-SIM 2.12 passes it no
obstacles). troop: the loop itself (`troop.core.loop.run_steps`: sensing, planner=orca, motion,
the safe-distance rule, arrivals, the smallest separation).
"""

from __future__ import annotations

from troop import kernels  # noqa: F401  (first, before numpy: it pins numpy's kernels)

# isort: split
import argparse
import itertools
import math
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from troop.app.configs import compose_config
from troop.config.rules import validate
from troop.config.schema import BoxConfig, Config
from troop.core.loop import run_steps
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario

SPEED = 1.5  # units/s: lambda = 0.15 at dt = 0.1
DT = 0.1
VEHICLE_RADIUS = 0.25
SAFE_RADIUS = 0.15  # IR-SIM adds it to the shape's radius: 0.4 in all, troop's planner.radius


def circle(m: int) -> tuple[float, np.ndarray]:
    """The circle's radius and the (m, 2) starts on it (centre 0); goals are -starts."""
    radius = max(16.0, m / (2.0 * math.pi))
    angles = np.arange(m) * (2.0 * math.pi / m)
    return radius, radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def irsim_world(m: int) -> str:
    """IR-SIM's YAML for the circle of m omni robots under its `orca` group behaviour."""
    radius, _ = circle(m)
    side = 2.0 * radius + 10.0
    return f"""world:
  height: {side}
  width: {side}
  step_time: {DT}
robot:
  - number: {m}
    kinematics: {{name: 'omni'}}
    shape: {{name: 'circle', radius: {VEHICLE_RADIUS}}}
    distribution: {{name: 'circle', radius: {radius}, center: [{side / 2}, {side / 2}]}}
    vel_max: [{SPEED}, {SPEED}]
    group_behavior: {{name: 'orca', neighborDist: 15.0, maxNeighbors: 10, timeHorizon: 5.0,
                      timeHorizonObst: 5.0, safe_radius: {SAFE_RADIUS}}}
"""


def irsim_seconds(m: int, steps: int) -> float:
    """Seconds of `steps` IR-SIM steps after one warm-up step."""
    import irsim  # only here: it brings matplotlib and its own logging

    with tempfile.TemporaryDirectory() as folder:
        world = Path(folder) / "circle.yaml"
        world.write_text(irsim_world(m))
        env = irsim.make(str(world), display=False, save_ani=False)
        env.step()
        started = time.perf_counter()
        for _ in range(steps):
            env.step()
        seconds = time.perf_counter() - started
        env.end()
    return seconds


def troop_config(m: int, steps: int) -> Config:
    """planner=orca on the circle: no obstacles, equal steps, the same agent radius."""
    config = compose_config("planner=orca", f"planner.radius={VEHICLE_RADIUS + SAFE_RADIUS}")
    radius, starts = circle(m)
    edge = radius + 5.0
    scenario = replace(
        config.scenario,
        name="circle",
        workspace=BoxConfig(lower=[-edge, -edge], upper=[edge, edge]),
        starts=starts.tolist(),
        goals=(-starts).tolist(),
        vehicle_goal=list(range(m)),
        step_range=[SPEED * DT, SPEED * DT],
        vehicle_radius=VEHICLE_RADIUS,
        dt=DT,
        max_steps=steps + 2,  # the warm-up and the timed steps, never cut by the default
        obstacles=replace(config.scenario.obstacles, count=0, region=None),
    )
    validate(scenario, "scenario")
    return replace(config, scenario=scenario)


def troop_seconds(m: int, steps: int) -> float:
    """Seconds of `steps` whole steps of troop's loop after one warm-up step."""
    config = troop_config(m, steps)
    scenario = build_scenario(config.scenario, config.seed)
    records = run_steps(config, scenario, make_planner(config.planner, scenario))
    stamps = [time.perf_counter() for _ in itertools.islice(records, steps + 2)]
    records.close()
    assert len(stamps) == steps + 2, "a vehicle arrived: the circle is too small"
    return stamps[-1] - stamps[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 100, 400, 1000])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rows = []
    for m in args.sizes:
        irsim, troop = math.inf, math.inf
        for _ in range(args.repeats):
            irsim = min(irsim, irsim_seconds(m, args.steps))
            troop = min(troop, troop_seconds(m, args.steps))
        rows.append((m, m * args.steps / irsim, m * args.steps / troop))
    header = ("agents", "IR-SIM orca agent-steps/s", "troop orca agent-steps/s", "ratio")
    print(f"{header[0]:>7} {header[1]:>26} {header[2]:>25} {header[3]:>6}")
    for m, irsim_rate, troop_rate in rows:
        print(f"{m:>7} {irsim_rate:>26,.0f} {troop_rate:>25,.0f} {troop_rate / irsim_rate:>6.1f}")


if __name__ == "__main__":
    main()
