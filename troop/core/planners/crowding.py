"""Dense crowds (scenario.safe_passes > 1): the planner's safe-distance rule (Step 10) repeated
within one step until no pair it can move is closer than the safe distance, or `passes` times.

One pass shifts every close pair apart at once; in a crowd a vehicle between two neighbours
takes both pushes and they cancel, so a row of vehicles squeezed side by side stays squeezed
(`scenario=swarm` at 1000 vehicles: pairs at 0.2). Repeating the pass spreads the row.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from troop.core.planners.base import Planner, Wrapped
from troop.core.proximity import Proximity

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


class RepeatedShift(Wrapped):
    """`inner`, its safe-distance rule repeated up to `passes` times a step (`with_passes`)."""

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


def with_passes(planner: Planner, passes: int) -> Planner:
    """`planner` with its safe-distance rule repeated up to `passes` times (itself for 1)."""
    return planner if passes == 1 else RepeatedShift(planner, passes)
