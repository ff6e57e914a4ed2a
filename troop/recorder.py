"""The small interface between the simulation loop and whatever records a run."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from troop.planner import CostTerms


@dataclass(frozen=True)
class StepRecord:
    """Pose k of the troop and, for k < K, the costs evaluated there (None at the final pose)."""

    step: int  # k
    positions: np.ndarray  # (m, 2)
    headings: np.ndarray  # (m,)
    arrived: np.ndarray  # (m,) bool
    costs: CostTerms | None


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
