"""The planner interface: at every pose the loop asks a planner where each vehicle heads.

A planner is built for one run from its config (one schema per option of the `planner` config
group) and the scenario (see `troop.core.planners.make_planner`), and answers `plan` for the
whole troop at once. Its decision data are four term vectors per vehicle (`CostTerms`, logged as
troop.CostVectors): a sampling planner's cost over its N contour directions; any other planner
says in `log_metadata()["decision"]` (`DECISION_KINDS`) what its L entries are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from troop.config.schema import ClampAt, PerturbationConfig
from troop.core.behaviour import safe_distance_shift
from troop.core.proximity import Proximity
from troop.core.sensing import Perception
from troop.core.space import heading_vectors
from troop.core.world import Obstacles

DECISION_KINDS = {  # log_metadata()["decision"]["kind"] of a planner without a contour
    "potential": ("U", "dU/dx", "dU/dy"),  # each term's potential and gradient at the pose
    "velocity": ("vx", "vy"),  # goal: preferred velocity; composite: the one chosen
}


def decision_metadata(kind: str) -> dict[str, Any]:
    """troop.world's `decision` entry of a planner without a contour (a kind of DECISION_KINDS)."""
    return {"kind": kind, "entries": list(DECISION_KINDS[kind])}


@dataclass(frozen=True)
class CostTerms:
    """The weighted terms of every vehicle's decision, each (m, L): a sampling planner's costs
    over its N contour directions (L = N), or the entries its `decision` metadata names."""

    goal: np.ndarray  # w2 * g
    obstacle: np.ndarray  # w1 * M_p
    neighbour: np.ndarray  # w3 * neighbour peaks
    composite: np.ndarray  # their sum

    @property
    def chosen(self) -> np.ndarray:
        """(m,) index of the cheapest direction, ties to the lowest index (Step 5)."""
        return np.argmin(self.composite, axis=1)


@dataclass(frozen=True)
class EntryTerms(CostTerms):
    """The terms of a planner without a contour, each (m, L) over the entries its `decision`
    metadata names: no direction is chosen among them, so `chosen` is 0 for every vehicle."""

    @property
    def chosen(self) -> np.ndarray:
        """(m,) zeros."""
        return np.zeros(len(self.composite), dtype=np.intp)


@dataclass(frozen=True)
class Plan:
    """The planner's answer at pose k."""

    headings: np.ndarray  # (m,) angle (in 3-D: (m, 3) unit vector) of each vehicle's chosen
    # direction of motion (`troop.core.space`)
    costs: CostTerms  # the decision data the recorders log (Figs. 7 and 8)
    speeds: np.ndarray | None = None  # (m,) fraction of lambda_i in [0, 1] (None: all 1)


@dataclass(frozen=True)
class Contour:
    """The directions a sampling planner scores at radius r around each vehicle: headings
    theta_m (N,) in the plane, unit vectors u_m (N, 3) in 3-D (`troop.core.space`)."""

    headings: np.ndarray  # (N,) theta_m, or (N, 3) u_m
    radius: float  # r

    @property
    def directions(self) -> np.ndarray:
        """(N, D) unit vectors u_m."""
        return heading_vectors(self.headings)


class Planner(Protocol):
    @property
    def contour(self) -> Contour | None:
        """What its cost vectors are indexed by (None: not a sampling planner)."""
        ...

    @property
    def perturbation(self) -> PerturbationConfig:
        """Steps 13-14, applied by the loop after the planner's step."""
        ...

    @property
    def clamp_at(self) -> ClampAt | None:
        """Where the loop clamps into the workspace (None: the scenario's `clamp_at`)."""
        ...

    def keep_apart(
        self,
        positions: np.ndarray,
        movable: np.ndarray,
        safe_distance: float,
        proximity: Proximity,
    ) -> np.ndarray:
        """The reactive safe-distance rule (Step 10) the loop applies after motion and
        perturbation: positions (m, D), movable (m,), the pair searches over those positions
        (`Proximity.moved` from the pose before) -> (m, D)."""
        ...

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        arrived: np.ndarray,
        perception: Perception,
    ) -> Plan:
        """positions, predicted (next pose of each vehicle, as the others expect it) and
        targets (m, D), arrived (m,) (the loop never moves those again), what the troop perceives
        at this step (the obstacles each vehicle knows, the neighbours it sees) -> the chosen
        headings and their costs."""
        ...

    def obstacle_field(self, points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
        """The obstacle function this planner scores, at (..., D) points -> (...) (M_p)."""
        ...

    def log_metadata(self) -> dict[str, Any]:
        """Its parameters, as the log's troop.world metadata holds them (JSON values)."""
        ...


class TroopRules:
    """What a planner that keeps the scenario's rules inherits: the all-pairs safe-distance shift
    (`troop.core.behaviour.safe_distance_shift`) and the scenario's clamp."""

    clamp_at: ClampAt | None = None

    def keep_apart(
        self,
        positions: np.ndarray,
        movable: np.ndarray,
        safe_distance: float,
        proximity: Proximity,
    ) -> np.ndarray:
        return safe_distance_shift(positions, movable, safe_distance, proximity)


class Wrapped:
    """A planner built around `inner` (escape, the repeated shift): every part it does not
    override is the inner planner's."""

    def __init__(self, inner: Planner) -> None:
        self.inner = inner

    @property
    def contour(self) -> Contour | None:
        return self.inner.contour

    @property
    def perturbation(self) -> PerturbationConfig:
        return self.inner.perturbation

    @property
    def clamp_at(self) -> ClampAt | None:
        return self.inner.clamp_at

    def keep_apart(
        self,
        positions: np.ndarray,
        movable: np.ndarray,
        safe_distance: float,
        proximity: Proximity,
    ) -> np.ndarray:
        return self.inner.keep_apart(positions, movable, safe_distance, proximity)

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        arrived: np.ndarray,
        perception: Perception,
    ) -> Plan:
        return self.inner.plan(positions, predicted, targets, arrived, perception)

    def obstacle_field(self, points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
        return self.inner.obstacle_field(points, obstacles)

    def log_metadata(self) -> dict[str, Any]:
        return self.inner.log_metadata()
