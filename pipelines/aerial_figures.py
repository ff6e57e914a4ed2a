"""Figures of an aerial troop (a 3-D run: troop.world `dimensions` 3), beside the paper's
figures, which become top views there (`pipelines.drawing.top`):

- `altitude.png`: every vehicle's altitude z against the iteration k (the time t = k dt on the
  top axis), in its group's colour, each group's goal altitudes as dashed lines with their
  tolerance band, each vehicle's arrival (the metrics' definition) as a dot.

Drawn with `pipelines.drawing`; nothing is drawn for a run in the plane.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from pipelines.drawing import (
    ITERATION,
    TRACE_SIZE,
    add_legend,
    arrivals,
    group_colour,
    groups,
    legend_entry,
    new_figure,
    polylines,
)
from pipelines.read import RunLog

ALTITUDE = "altitude z (distance units)"
ARRIVED: dict[str, Any] = {"markeredgecolor": "black", "markersize": 5, "linestyle": "none"}


def altitude_tracks(log: RunLog, members: np.ndarray) -> np.ndarray:
    """(K+1, p, 2) the points (k, z_k) of the p vehicles `members` at poses k = 0..K."""
    k = np.arange(log.steps + 1, dtype=float)[:, None]
    return np.stack(np.broadcast_arrays(k, log.positions[:, members, 2]), axis=-1)


def draw_goal_altitudes(ax: Axes, log: RunLog, group: int, members: np.ndarray) -> None:
    """The altitudes of the goals of a group's vehicles, dashed in its colour, with the band of
    the goal tolerance around each (arrival is within the tolerance in all three axes at once,
    so a vehicle in the band has not yet arrived unless it is also near in x and y)."""
    colour, tolerance = group_colour(group), log.world["goal_tolerance"]
    for height in np.unique(log.targets[members, 2]):
        ax.axhline(height, color=colour, linestyle="--", linewidth=1.2)
        if tolerance is not None:
            ax.axhspan(height - tolerance, height + tolerance, color=colour, alpha=0.12, lw=0)


def draw_arrivals(ax: Axes, log: RunLog, group: int, members: np.ndarray) -> None:
    """A dot at (k, z_k) where each of the vehicles `members` arrived."""
    arrived_at = arrivals(log)[members]
    done = arrived_at >= 0
    heights = log.positions[arrived_at[done], members[done], 2]
    ax.plot(arrived_at[done], heights, "o", color=group_colour(group), **ARRIVED)


def altitude(log: RunLog) -> Figure:
    """Every vehicle's altitude z against the iteration k and the time, by group, each group's
    goal altitudes and the vehicles' arrivals marked."""
    fig = new_figure(TRACE_SIZE)
    ax = fig.add_subplot()
    m = log.n_vehicles
    scale = min(1.0, np.sqrt(10 / m))
    for g, members in groups(log):
        draw_goal_altitudes(ax, log, g, members)
        ax.plot(
            *polylines(altitude_tracks(log, members)).T,
            color=group_colour(g),
            linewidth=1.4 * max(scale, 0.4),
            alpha=max(scale, 0.35),
            label=f"group {g} ({len(members)})",
        )
        draw_arrivals(ax, log, g, members)
    ax.plot([], [], linestyle="--", color="grey", label="goal altitude")
    if log.world["goal_tolerance"] is not None:
        legend_entry(ax, "goal tolerance", marker="s", color="0.85", markersize=10)
        legend_entry(ax, "arrival", marker="o", color="grey", markeredgecolor="black")
    lower, upper = log.world["workspace"]
    ax.set(xlim=(0, max(log.steps, 1)), ylim=(lower[2], upper[2]), xlabel=ITERATION)
    ax.set_ylabel(ALTITUDE)
    dt = log.world["dt"]
    time = ax.secondary_xaxis("top", functions=(lambda k: k * dt, lambda t: t / dt))
    time.set_xlabel(f"time t = k dt (s; dt = {dt:g} s)")
    ax.set_title(f"Altitude of {m} vehicle{'s' * (m != 1)} against time, k = 0..{log.steps}")
    add_legend(fig, ax)
    return fig


def aerial_figure_makers(log: RunLog) -> list[tuple[str, Callable[[], Figure]]]:
    """The figures of a 3-D run (none in the plane)."""
    if log.dims == 2:
        return []
    return [("altitude", partial(altitude, log))]
