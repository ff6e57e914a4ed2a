"""The small interface between the simulation loop and whatever records a run."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from troop.config import CostsConfig, CostSelection
from troop.planner import CostTerms


def cost_vehicles(selection: CostsConfig, n_vehicles: int) -> np.ndarray:
    """Indices of the vehicles whose cost vectors are recorded, ascending."""
    if selection.vehicles is CostSelection.all:
        return np.arange(n_vehicles)
    if selection.vehicles is CostSelection.first:
        return np.arange(min(selection.first, n_vehicles))
    return np.unique(np.asarray(selection.listed, dtype=np.intp))


@dataclass(frozen=True)
class StepRecord:
    """Pose k of the troop and, for k < K, the costs evaluated there (None at the final pose)."""

    step: int  # k
    positions: np.ndarray  # (m, 2)
    headings: np.ndarray  # (m,)
    arrived: np.ndarray  # (m,) bool
    costs: CostTerms | None
    min_separation: float  # the smallest distance between two vehicles at pose k (inf if alone)


@dataclass(frozen=True)
class RunOutcome:
    complete: bool  # False when the run was cut short by an error or Ctrl-C
    steps: int  # K, the number of steps taken
    reason: str  # "all arrived", "max_steps", or the exception's name


class Recorder(Protocol):
    def record(self, step: StepRecord) -> None:
        """Take pose k (and its costs); called for k = 0..K in order."""

    def close(self, outcome: RunOutcome) -> None:
        """Finish the output, valid and marked complete or incomplete; called exactly once."""


class Recorders:
    """Feeds several recorders as one."""

    def __init__(self, recorders: list[Recorder]) -> None:
        self.recorders = recorders

    def record(self, step: StepRecord) -> None:
        for recorder in self.recorders:
            recorder.record(step)

    def close(self, outcome: RunOutcome) -> None:
        for recorder in self.recorders:
            recorder.close(outcome)


class TrajectoryRecorder:
    """Keeps every pose in memory: (K+1, m, 2) positions after `close` (for studies and tests)."""

    def __init__(self) -> None:
        self.poses: list[np.ndarray] = []
        self.outcome: RunOutcome | None = None

    def record(self, step: StepRecord) -> None:
        self.poses.append(step.positions.copy())

    def close(self, outcome: RunOutcome) -> None:
        self.outcome = outcome

    @property
    def positions(self) -> np.ndarray:
        return np.stack(self.poses)
