"""The state types of a run: the troop's state (per pose) and the record of each step that the
loop hands out. Arrays: positions (m, D), per-vehicle values (m,)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from troop.core.planners.base import CostTerms
from troop.core.sensing import Perception
from troop.core.world import Obstacles


@dataclass(frozen=True)
class TroopState:
    positions: np.ndarray  # (m, D) pose k
    displacement: np.ndarray  # (m, D) pose k minus pose k-1 (zero at k = 0)
    headings: np.ndarray  # (m,) the last chosen direction (toward the goal at k = 0)
    arrived: np.ndarray  # (m,) bool
    arrival_step: np.ndarray  # (m,) first k at which the vehicle was within tolerance, -1 if not

    @property
    def predicted(self) -> np.ndarray:
        """Positions predicted for the next pose: last position plus last displacement."""
        return self.positions + self.displacement


@dataclass(frozen=True)
class StepRecord:
    """Pose k of the troop and, for k < K, the planner's decision there (None at the final pose)."""

    step: int  # k
    state: TroopState  # at pose k
    costs: CostTerms | None  # the planner's cost vectors at pose k
    min_separation: float  # the smallest distance between two vehicles at pose k (inf if alone)
    planner_seconds: float  # wall-clock time of the planner at pose k (0 at the final pose)
    obstacles: Obstacles | None = None  # the obstacles' true centres at pose k
    perception: Perception | None = None  # what the troop perceived at pose k

    @property
    def positions(self) -> np.ndarray:
        return self.state.positions

    @property
    def headings(self) -> np.ndarray:
        return self.state.headings

    @property
    def arrived(self) -> np.ndarray:
        return self.state.arrived
