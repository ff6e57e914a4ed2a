"""Judging a finished run: did every vehicle arrive without contacts or entering a core?"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from troop.config.schema import Config
from troop.core.loop import RunTally, min_separation, run_steps
from troop.core.planners import make_planner
from troop.core.scenario import Scenario, build_scenario
from troop.core.world import World, core_distances


@dataclass(frozen=True)
class Verdict:
    arrived: bool  # every vehicle reached its goal
    min_separation: float  # smallest distance between two vehicles over the run
    contacts: int  # poses at which some pair was closer than 2 vehicle radii
    min_core_clearance: float  # smallest distance to a centre, in widths, over the run
    core_entries: int  # poses at which some vehicle was inside a core
    parked_core_entries: int  # of those, poses at which a vehicle already at its goal was in
    mean_path_ratio: float  # path ratio of the vehicles that arrived, averaged (nan: none did)

    @property
    def success(self) -> bool:
        return self.arrived and self.contacts == 0 and self.core_entries == 0


def judge(scenario: Scenario, positions: np.ndarray, arrival_step: np.ndarray) -> Verdict:
    """(K+1, m, D) positions of a run of `scenario` -> its Verdict."""
    separation = np.array([min_separation(p) for p in positions])
    clearance = vehicle_clearance(scenario.world, positions)  # (K+1, m)
    inside = clearance < scenario.core_radius
    parked = (arrival_step >= 0) & (np.arange(len(positions))[:, None] >= arrival_step)
    return Verdict(
        arrived=bool(np.all(arrival_step >= 0)),
        min_separation=float(separation.min()),
        contacts=int(np.sum(separation < 2 * scenario.vehicle_radius)),
        min_core_clearance=float(clearance.min()) if clearance.size else float("inf"),
        core_entries=int(np.sum(inside.any(axis=1))),
        parked_core_entries=int(np.sum((inside & parked).any(axis=1))),
        mean_path_ratio=mean_or_nan(
            path_ratios(positions, scenario.targets, arrival_step >= 0, scenario.goal_tolerance)
        ),
    )


def path_ratios(
    positions: np.ndarray, targets: np.ndarray, arrived: np.ndarray, goal_tolerance: float | None
) -> np.ndarray:
    """(K+1, m, D) positions, (m, D) targets, (m,) arrived -> (m,) each vehicle's path length
    over the straight distance it had to cover (start to goal less the tolerance, as
    pipelines.metrics); nan for a vehicle that did not arrive or started within the tolerance."""
    path = np.linalg.norm(np.diff(positions, axis=0), axis=-1).sum(axis=0)
    straight = np.linalg.norm(positions[0] - targets, axis=-1) - (goal_tolerance or 0.0)
    ratio = path / np.where(straight > 0, straight, np.inf)
    return np.where(arrived & (straight > 0), ratio, np.nan)


def mean_or_nan(values: np.ndarray) -> float:
    """The mean of the values that are not nan; nan when none is."""
    kept = values[~np.isnan(values)]
    return float(kept.mean()) if kept.size else float("nan")


def vehicle_clearance(world: World, positions: np.ndarray) -> np.ndarray:
    """(K+1, m, D) positions -> (K+1, m) each vehicle's distance to the nearest obstacle centre
    in its widths, against each obstacle where it is at that pose (inf without obstacles)."""
    if not len(world.obstacles):
        return np.full(positions.shape[:2], np.inf)
    if world.moving:
        return np.stack(
            [core_distances(p, world.obstacles_at(k)).min(axis=1) for k, p in enumerate(positions)]
        )
    flat = core_distances(positions.reshape(-1, positions.shape[-1]), world.obstacles)
    return flat.min(axis=1).reshape(positions.shape[:2])


def trajectory(config: Config, seed: int) -> tuple[Scenario, np.ndarray, RunTally]:
    """Run `config` for `seed` in memory: its scenario, (K+1, m, D) positions and tally."""
    config = replace(config, seed=seed)
    scenario = build_scenario(config.scenario, seed)
    tally = RunTally()
    poses = []
    for record in run_steps(config, scenario, make_planner(config.planner, scenario)):
        tally.add(record)
        poses.append(record.positions)
    return scenario, np.stack(poses), tally


def run_seeds(config: Config, seeds: Iterable[int]) -> list[Verdict]:
    """Run `config` for each seed in memory (no files) and judge every run."""
    verdicts = []
    for seed in seeds:
        scenario, positions, tally = trajectory(config, seed)
        verdicts.append(judge(scenario, positions, tally.arrival_step))
    return verdicts
