"""What the recording draws of a decision that is not a contour's (troop.world `decision`).

- `potential` (entries U, dU/dx, dU/dy): an arrow /world/decision/{i}/descent of -grad U (the
  composite's gradient) at the vehicle, DECISION_ARROW of the workspace's longest side long
  (the vehicle steps lambda_i along it whatever |grad U|: its size is in the bar charts); the
  /chosen/{i}/{term} lines are each term's U.
- `velocity` (entries vx, vy): arrows /preferred (the goal term) and /chosen (the composite) of
  the velocity x VELOCITY_STEPS dt, where it would take the vehicle in that many steps; the
  /chosen/{i}/{term} lines are each term's speed.

Arrays: costs (s, 4, c, L) in TERMS order, positions (s, c, 2).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from troop.log_contract import TERMS
from troop.record.recorder import RunHeader

DECISION_ARROW = 0.05  # the descent arrow's length, x the workspace's longest side
VELOCITY_STEPS = 10.0  # velocity arrows: the displacement over this many steps
ARROWS = {  # kind -> (entity name, term drawn) per arrow
    "potential": (("descent", "composite"),),
    "velocity": (("preferred", "goal"), ("chosen", "composite")),
}


def decision(header: RunHeader) -> dict[str, Any] | None:
    """The planner's troop.world `decision` ({kind, entries}), None for a contour planner."""
    return header.planner_metadata.get("decision") if header.contour is None else None


def chosen_values(header: RunHeader, costs: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """(s, 4, c) per term: the chosen direction's cost (contour), U (potential) or the speed
    (velocity)."""
    found = decision(header)
    if found is None:
        return np.take_along_axis(costs, chosen[:, None, :, None], axis=3)[..., 0]
    if found["kind"] == "potential":
        return costs[..., 0]
    return np.hypot(costs[..., 0], costs[..., 1])


def decision_arrows(header: RunHeader, costs: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """(entity name, (s, c, 2) vectors) of each arrow drawn at the vehicles."""
    found = decision(header)
    assert found is not None, "a contour planner draws its contour"
    arrows = []
    for name, term in ARROWS[found["kind"]]:
        values = costs[:, TERMS.index(term)]
        if found["kind"] == "potential":
            descent = -values[..., 1:3]
            norm = np.linalg.norm(descent, axis=-1, keepdims=True)
            workspace = header.scenario.world.workspace
            length = DECISION_ARROW * float(np.max(workspace.upper - workspace.lower))
            vectors = length * np.divide(descent, norm, out=np.zeros_like(descent), where=norm > 0)
        else:
            vectors = VELOCITY_STEPS * header.scenario.dt * values[..., :2]
        arrows.append((name, vectors))
    return arrows


def cost_axis(header: RunHeader) -> tuple[np.ndarray, str]:
    """The cost bar charts' (L,) abscissae and what their titles add about them: theta_m in
    degrees and nothing (a contour in the plane, as the paper's Fig. 8), the direction index
    m = 0..N-1 (a contour in 3-D: its lattice directions have no angle), or the decision's
    entry index and the entries' names."""
    found = decision(header)
    if found is not None:
        return np.arange(len(found["entries"])), f" ({', '.join(found['entries'])})"
    assert header.contour is not None
    headings = header.contour.headings  # (N,) angles or (N, 3) unit vectors
    if headings.ndim == 1:
        return np.degrees(headings), ""
    return np.arange(len(headings)), f" (direction index m = 0..{len(headings) - 1})"
