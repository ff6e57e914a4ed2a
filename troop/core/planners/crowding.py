"""Dense crowds: the planner's safe-distance rule (Step 10) repeated within one step
(scenario.safe_passes > 1) and kept out of obstacle cores (scenario.core_guard).

One pass shifts every close pair apart at once; in a crowd a vehicle between two neighbours
takes both pushes and they cancel, so a row of vehicles squeezed side by side stays squeezed
(`scenario=swarm` at 1000 vehicles: pairs at 0.2). Repeating the pass spreads the row.

A vehicle beside an obstacle with a dozen neighbours behind it is pushed by the shift into
the core that its own step kept out of (`scenario=crowd` at 10,000 vehicles: down to 0.88
widths from a centre). The guard ends every pass by moving each vehicle the shift left inside
a core out to the core's edge, along the ray from the centre: the core takes the push, as a
vehicle that cannot move takes none of a pair's shift. The guard reads the true obstacles
(static ones: a contact with the core, not a sensing).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from troop.core.planners.base import Planner, Wrapped
from troop.core.proximity import Proximity
from troop.core.sensing import close_pairs
from troop.core.world import Obstacles

if TYPE_CHECKING:  # troop.core.scenario imports the planners (their Contour)
    from troop.core.scenario import Scenario

SETTLED = 1e-9  # a pass that moves no vehicle farther than this x safe_distance ends the rule
EDGE = 1e-9  # the guard leaves a vehicle this fraction of the core's radius outside its edge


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


class RepeatedShift(Wrapped):
    """`inner`, its safe-distance rule repeated up to `passes` times a step (`for_crowds`)."""

    def __init__(self, inner: Planner, passes: int) -> None:
        super().__init__(inner)
        self.passes = passes

    def keep_apart(
        self,
        positions: np.ndarray,
        movable: np.ndarray,
        safe_distance: float,
        proximity: Proximity,
    ) -> np.ndarray:
        inner = self.inner.keep_apart
        return repeated_shift(inner, positions, movable, safe_distance, self.passes, proximity)


def out_of_cores(
    positions: np.ndarray, movable: np.ndarray, obstacles: Obstacles, core_radius: float
) -> np.ndarray:
    """positions (m, D), movable (m,) -> (m, D): every movable vehicle closer to a centre x_j
    than core_radius v_j moved along the ray from x_j to (1 + EDGE) core_radius v_j from it
    (its lowest such obstacle; at the centre itself, toward +x). `positions` itself when no
    vehicle is inside a core."""
    owner, peak = close_pairs(positions, obstacles.centres, core_radius * obstacles.widths)
    inside = movable[owner]
    owner, first = np.unique(owner[inside], return_index=True)
    if len(owner) == 0:
        return positions
    peak = peak[inside][first]
    away = positions[owner] - obstacles.centres[peak]  # (k, D)
    length = np.linalg.norm(away, axis=1)
    ray = np.divide(away, length[:, None], out=np.zeros_like(away), where=length[:, None] > 0)
    ray[length == 0, 0] = 1.0
    edge = (1.0 + EDGE) * core_radius * obstacles.widths[peak]
    moved = positions.copy()
    moved[owner] = obstacles.centres[peak] + edge[:, None] * ray
    return moved


class CoreGuard(Wrapped):
    """`inner`, its safe-distance rule followed by `out_of_cores` (scenario.core_guard).
    `moved_out` counts the vehicles it moved, over the run (a vehicle once per pass)."""

    def __init__(self, inner: Planner, obstacles: Obstacles, core_radius: float) -> None:
        super().__init__(inner)
        self.obstacles, self.core_radius = obstacles, core_radius
        self.moved_out = 0

    def keep_apart(
        self,
        positions: np.ndarray,
        movable: np.ndarray,
        safe_distance: float,
        proximity: Proximity,
    ) -> np.ndarray:
        shifted = self.inner.keep_apart(positions, movable, safe_distance, proximity)
        guarded = out_of_cores(shifted, movable, self.obstacles, self.core_radius)
        if guarded is not shifted:
            self.moved_out += int(np.sum(np.any(guarded != shifted, axis=1)))
        return guarded


def for_crowds(planner: Planner, scenario: Scenario) -> Planner:
    """`planner` with the scenario's crowd options: its safe-distance rule kept out of the
    (static) obstacles' cores when `core_guard`, then repeated `safe_passes` times (each pass
    guarded); itself when both are off."""
    if scenario.core_guard:
        planner = CoreGuard(planner, scenario.world.obstacles, scenario.core_radius)
    passes = scenario.safe_passes
    return planner if passes == 1 else RepeatedShift(planner, passes)
