"""The planner interface: at every pose the loop asks a planner where each vehicle heads.

A planner is built from its config (one schema per option of the `planner` config group, see
`troop.core.planners.make_planner`) and answers `plan` for the whole troop at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from troop.config.schema import PerturbationConfig
from troop.core.sensing import Perception
from troop.core.world import Obstacles


@dataclass(frozen=True)
class CostTerms:
    """The weighted terms of every vehicle's sampled directions, each (m, N)."""

    goal: np.ndarray  # w2 * g
    obstacle: np.ndarray  # w1 * M_p
    neighbour: np.ndarray  # w3 * neighbour peaks
    composite: np.ndarray  # their sum

    @property
    def chosen(self) -> np.ndarray:
        """(m,) index of the cheapest direction, ties to the lowest index (Step 5)."""
        return np.argmin(self.composite, axis=1)


@dataclass(frozen=True)
class Plan:
    """The planner's answer at pose k."""

    headings: np.ndarray  # (m,) angle of each vehicle's chosen direction of motion
    costs: CostTerms  # the decision data the recorders log (Figs. 7 and 8)


@dataclass(frozen=True)
class Contour:
    """The directions a sampling planner scores: theta_m (N,) at radius r around each vehicle."""

    angles: np.ndarray  # (N,) theta_m
    radius: float  # r


class Planner(Protocol):
    contour: Contour  # what its cost vectors are indexed by
    perturbation: PerturbationConfig  # Steps 13-14, applied by the loop after the planner's step

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        perception: Perception,
    ) -> Plan:
        """positions, predicted (next pose of each vehicle, as the others expect it) and
        targets (m, D), what the troop perceives at this step (the obstacles each vehicle knows,
        the neighbours it sees) -> the chosen headings and their costs."""
        ...

    def obstacle_field(self, points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
        """The obstacle function this planner scores, at (..., D) points -> (...) (M_p)."""
        ...

    def log_metadata(self) -> dict[str, Any]:
        """Its parameters, as the log's troop.world metadata holds them (JSON values)."""
        ...
