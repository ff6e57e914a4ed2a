"""How the recording looks: colours of groups, terms and costs, and the run's status text."""

from __future__ import annotations

from typing import Final

import numpy as np

from troop.log_contract import COMPLETE, GROUP_COLOURS, INCOMPLETE
from troop.record.recorder import RunHeader, RunOutcome

MAP_COLORMAP: Final = "magma"  # black where M_p is 0: group colours stand out
TERM_COLOURS = {
    "goal": (44, 160, 44),
    "obstacle": (214, 39, 40),
    "neighbour": (148, 103, 189),
    "composite": (31, 119, 180),
}
COST_RAMP = np.array(  # contour colours from the cheapest to the dearest point (YlOrRd)
    [(255, 255, 178), (254, 204, 92), (253, 141, 60), (240, 59, 32), (189, 0, 38)], dtype=float
)
SMALL_TROOP = 20  # up to this size: labelled vehicles, bold trails and goal circles; beyond, faint
PALETTE = np.array(GROUP_COLOURS, dtype=np.uint8)


def cost_colours(composite: np.ndarray) -> np.ndarray:
    """(..., N) composite costs -> (..., N, 3) uint8, each row ramped from cheapest to dearest."""
    low = composite.min(axis=-1, keepdims=True)
    span = np.maximum(composite.max(axis=-1, keepdims=True) - low, 1e-12)
    where = (composite - low) / span * (len(COST_RAMP) - 1)
    stops = np.arange(len(COST_RAMP))
    channels = [np.interp(where, stops, COST_RAMP[:, c]) for c in range(3)]
    return np.stack(channels, axis=-1).astype(np.uint8)


def group_colours(groups: np.ndarray, shade: float = 1.0) -> np.ndarray:
    """(m,) group indices -> (m, 3) uint8, darkened toward black by `shade` < 1.

    Darker, not translucent: the viewer draws lines and circles opaque.
    """
    return (PALETTE[groups % len(PALETTE)] * shade).astype(np.uint8)


def status_text(header: RunHeader, outcome: RunOutcome | None) -> str:
    """Markdown: the scenario, and complete or incomplete with the reason."""
    scenario = header.scenario
    head = (
        f"# troop: {scenario.name}\n\n"
        f"{scenario.n_vehicles} vehicles, {len(scenario.world.obstacles)} obstacles\n\n"
    )
    if outcome is None:
        return head + "**incomplete**: running, or stopped before the recording was closed"
    status = COMPLETE if outcome.complete else INCOMPLETE
    return head + f"**{status}** after {outcome.steps} steps ({outcome.reason})"
