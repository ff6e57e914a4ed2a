"""The state types of a run: the scenario (fixed), the troop's state (per pose) and the record
of each step that the loop hands out. Arrays: positions (m, D), per-vehicle values (m,)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from troop.config.schema import ClampAt
from troop.core.planners.base import CostTerms
from troop.core.world import World


@dataclass(frozen=True)
class Scenario:
    """Everything fixed for a run: the world and the troop's starts, goals and steps."""

    name: str
    world: World
    goals: np.ndarray  # (g, D) goal points
    starts: np.ndarray  # (m, D)
    targets: np.ndarray  # (m, D) each vehicle's own goal point
    vehicle_goal: np.ndarray  # (m,) goal index
    vehicle_group: np.ndarray  # (m,) group index
    steps: np.ndarray  # (m,) lambda_i
    vehicle_radius: float
    safe_distance: float
    goal_tolerance: float | None  # None: no goal stop
    core_radius: float  # in widths v_i
    max_steps: int
    dt: float
    clamp_at: ClampAt

    @property
    def n_vehicles(self) -> int:
        return len(self.starts)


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

    @property
    def positions(self) -> np.ndarray:
        return self.state.positions

    @property
    def headings(self) -> np.ndarray:
        return self.state.headings

    @property
    def arrived(self) -> np.ndarray:
        return self.state.arrived
