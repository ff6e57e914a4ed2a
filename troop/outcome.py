"""Judging a finished run: did every vehicle arrive without contacts or entering a core?"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from troop.config import Config
from troop.recorder import TrajectoryRecorder
from troop.scenario import build_scenario
from troop.seeding import stream
from troop.simulation import Scenario, min_separation, simulate
from troop.world import core_distances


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
    """(K+1, m, 2) positions of a run of `scenario` -> its Verdict."""
    separation = np.array([min_separation(p) for p in positions])
    if len(scenario.obstacles):
        flat = core_distances(positions.reshape(-1, 2), scenario.obstacles)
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


def run_seeds(config: Config, seeds: Iterable[int]) -> list[Verdict]:
    """Run `config` for each seed in memory (no files) and judge every run."""
    verdicts = []
    for seed in seeds:
        scenario = build_scenario(config.scenario, seed)
        trajectory = TrajectoryRecorder()
        summary = simulate(scenario, config.planner, stream(seed, "perturbation"), trajectory)
        verdicts.append(judge(scenario, trajectory.positions, summary.arrival_step))
    return verdicts
