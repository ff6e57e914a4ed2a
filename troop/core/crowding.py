"""Dense crowds (scenario.safe_passes > 1): the planner's safe-distance rule (Step 10) repeated
within one step until no pair it can move is closer than the safe distance, or `passes` times.

One pass shifts every close pair apart at once; in a crowd a vehicle between two neighbours
takes both pushes and they cancel, so a row of vehicles squeezed side by side stays squeezed
(`scenario=swarm` at 1000 vehicles: pairs at 0.2). Repeating the pass spreads the row.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from troop.config.schema import ClampAt, PerturbationConfig
from troop.core.proximity import Proximity
from troop.core.sensing import Perception
from troop.core.world import Obstacles

if TYPE_CHECKING:  # troop.core.planners imports this module (make_planner wraps with it)
    from troop.core.planners.base import Contour, Plan, Planner

SETTLED = 1e-9  # a pass that moves no vehicle farther than this x safe_distance ends the rule


KeepApart = Callable[[np.ndarray, np.ndarray, float, Proximity], np.ndarray]  # Planner's


def repeated_shift(
    keep_apart: KeepApart,
    positions: np.ndarray,
    movable: np.ndarray,
    safe: float,
    passes: int,
    proximity: Proximity,
) -> np.ndarray:
    """positions (m, D), movable (m,), their pair searches -> (m, D): `keep_apart` (a
    planner's Step 10) at most `passes` times, until a pass moves no vehicle by more than
    SETTLED * safe; each pass searches the positions the last one left (`Proximity.moved`)."""
    for _ in range(passes):  # a loop over passes; each pass is vectorised over the troop
        moved = keep_apart(positions, movable, safe, proximity)
        if moved is positions or np.max(np.abs(moved - positions)) <= SETTLED * safe:
            return moved
        positions, proximity = moved, proximity.moved(moved)
    return positions


class RepeatedShift:
    """`inner`, its safe-distance rule repeated up to `passes` times a step (`with_passes`)."""

    def __init__(self, inner: Planner, passes: int) -> None:
        self.inner, self.passes = inner, passes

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
        inner = self.inner.keep_apart
        return repeated_shift(inner, positions, movable, safe_distance, self.passes, proximity)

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


def with_passes(planner: Planner, passes: int) -> Planner:
    """`planner` with its safe-distance rule repeated up to `passes` times (itself for 1)."""
    return planner if passes == 1 else RepeatedShift(planner, passes)
