"""Judging a finished run: did every vehicle arrive without contacts or entering a core?"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from troop.config.schema import Config
from troop.core.loop import RunTally, min_separation, simulate
from troop.core.planners import make_planner
from troop.core.scenario import Scenario, build_scenario
from troop.core.seeding import stream
from troop.core.world import core_distances


@dataclass(frozen=True)
class Verdict:
    arrived: bool  # every vehicle reached its goal
    min_separation: float  # smallest distance between two vehicles over the run
    contacts: int  # poses at which some pair was closer than 2 vehicle radii
    min_core_clearance: float  # smallest distance to a centre, in widths, over the run
    core_entries: int  # poses at which some vehicle was inside a core

    @property
    def success(self) -> bool:
        return self.arrived and self.contacts == 0 and self.core_entries == 0


def judge(scenario: Scenario, positions: np.ndarray, arrival_step: np.ndarray) -> Verdict:
    """(K+1, m, D) positions of a run of `scenario` -> its Verdict."""
    separation = np.array([min_separation(p) for p in positions])
    obstacles = scenario.world.obstacles
    if len(obstacles):
        flat = core_distances(positions.reshape(-1, positions.shape[-1]), obstacles)
        clearance = flat.reshape(len(positions), -1).min(axis=1)
    else:
        clearance = np.full(len(positions), np.inf)
    return Verdict(
        arrived=bool(np.all(arrival_step >= 0)),
        min_separation=float(separation.min()),
        contacts=int(np.sum(separation < 2 * scenario.vehicle_radius)),
        min_core_clearance=float(clearance.min()),
        core_entries=int(np.sum(clearance < scenario.core_radius)),
    )


def trajectory(config: Config, seed: int) -> tuple[Scenario, np.ndarray, RunTally]:
    """Run `config` for `seed` in memory: its scenario, (K+1, m, D) positions and tally."""
    scenario = build_scenario(config.scenario, seed)
    tally = RunTally()
    poses = []
    for record in simulate(scenario, make_planner(config.planner), stream(seed, "perturbation")):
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
