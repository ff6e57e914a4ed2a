"""The paper's pseudo-code read as written (Section 4.1, Steps 1-16): `planner=paper_literal`.

Each vehicle i scores N points x_im = p_i + r [cos theta_m, sin theta_m], theta_m = m 2 pi / N, with
  J_im = w1 M_p(x_im) + w2 g(x_im)
(Steps 3-4: the obstacle and goal functions alone; the pseudo-code has no neighbour term, so the
logged neighbour vector is zeros) and steps toward argmin_m J_im (Steps 5-6). Readings:
- Step 7, "repeat steps 2 to 5 for all subsequent robots": one vehicle after another, each moving
  before the next plans. J_im reads p_i, the goal and the obstacles i knows, never another
  vehicle, so planning in sequence chooses the same headings as planning all at once: the troop
  is planned at once (tests/unit/core/test_literal.py checks it against a sequential run).
  The obstacles a vehicle knows are sensed once per step, at the poses where the step starts.
- Step 3, "the furthest obstacle distances from each point": M_p is eq. (12), the sum of the
  peaks (`obstacle_combine: sum`); `max` (the largest peak) is the other reading.
- Steps 8-12: consecutive pairs (i, i+1), x_i alone shifted by a fixed `shift`
  (`troop.core.behaviour.consecutive_pair_shift`).
- Clamping into the workspace at the start of each step ("Set x(min, max) <- Workspace").
- Steps 13-14: the pseudo-code's one-sided perturbation (`planner.perturbation`).
Arrays: positions (m, D), costs (m, N).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from troop.config.schema import ClampAt, LiteralPlannerConfig
from troop.core.behaviour import consecutive_pair_shift
from troop.core.planners.base import Contour, CostTerms, Plan
from troop.core.planners.contour import goal_and_obstacle_costs, scoring_metadata
from troop.core.proximity import Proximity
from troop.core.sensing import Perception
from troop.core.space import contour_headings
from troop.core.world import Obstacles, obstacle_map


def literal_costs(
    positions: np.ndarray,
    targets: np.ndarray,
    perception: Perception,
    planner: LiteralPlannerConfig,
) -> CostTerms:
    """Score every vehicle's contour (Steps 3-4): goal and obstacle terms, no neighbour term."""
    goal, obstacle = goal_and_obstacle_costs(positions, targets, perception, planner)
    return CostTerms(goal, obstacle, np.zeros_like(goal), goal + obstacle)


class LiteralPlanner:
    """Steps 1-16 as written: the contour scored by obstacles and goal, consecutive-pair shifts,
    clamping at the start of each step."""

    def __init__(self, config: LiteralPlannerConfig, dims: int) -> None:
        self.config = config
        self.contour = Contour(contour_headings(config.n_directions, dims), config.contour_radius)
        self.perturbation = config.perturbation

    @property
    def clamp_at(self) -> ClampAt:
        return ClampAt.start

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        arrived: np.ndarray,
        perception: Perception,
    ) -> Plan:
        costs = literal_costs(positions, targets, perception, self.config)
        return Plan(self.contour.headings[costs.chosen], costs)

    def keep_apart(
        self,
        positions: np.ndarray,
        movable: np.ndarray,
        safe_distance: float,
        proximity: Proximity,
    ) -> np.ndarray:
        return consecutive_pair_shift(positions, movable, safe_distance, self.config.shift)

    def obstacle_field(self, points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
        """M_p (eq. 12, or the largest peak) unweighted, at (..., D) points."""
        return obstacle_map(points, obstacles, self.config.obstacle_combine)

    def log_metadata(self) -> dict[str, Any]:
        """The parameters a reader needs to recompute the logged cost vectors, and the
        pseudo-code's rules (troop.world)."""
        c = self.config
        return {
            **scoring_metadata(self.contour, c),
            "w_neighbour": 0.0,  # no neighbour term: its vectors are zeros
            "step7": "one vehicle after another (the same headings as all at once)",
            "step10": "consecutive pairs, x_i alone",
            "shift": c.shift,
            "clamp_at": ClampAt.start.value,
        }
