"""Figures of the unknown, changing world (issue 10), from a run's log, drawn only when the log
holds their data:

- `world_tracks.png`, when the obstacles move (`/world/obstacle_poses`): the vehicles' paths and
  the obstacles' tracks from pose 0 to K, dots every few steps on both, the cores at pose K.
- `world_discovery.png`, when sensing is on (`/vehicles/sensing`): the paths, and each obstacle
  where it was first sensed (M_l, eq. 13) labelled with that pose k, a dotted line from the
  vehicle that sensed it; its core drawn by what the troop knew at the end (known, sensed but
  forgotten, never sensed).

Maps are in workspace coordinates, y up, equal aspect (in 3-D top views), drawn with
`pipelines.drawing`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from pipelines.drawing import (
    add_legend,
    draw_goals,
    draw_journeys,
    draw_obstacles,
    grey_map_axes,
    group_colour,
    legend_entry,
    map_axes,
    new_figure,
    polylines,
    top,
    top_view,
)
from pipelines.read import RunLog, SensingLog

TRACK_INK = "firebrick"  # the obstacles' tracks
STATES = {  # how an obstacle's core is drawn on the discovery figure: (line style, colour)
    "known at the end": ("-", "black"),
    "sensed, forgotten": ("--", "black"),
    "never sensed": (":", "dimgrey"),
}


def tick_steps(steps: int) -> int:
    """A round number of steps (1, 2 or 5 times a power of ten) that marks about five times."""
    rough = max(steps / 5, 1)
    power = 10 ** np.floor(np.log10(rough))
    return int(next(m * power for m in (1, 2, 5, 10) if m * power >= rough))


def world_tracks(log: RunLog) -> Figure:
    """The final paths with the obstacles' tracks (moving obstacles)."""
    assert log.obstacle_poses is not None, "drawn only when the obstacles move"
    tracks = log.obstacle_poses
    motion = log.world.get("obstacle_motion", {})
    fig = new_figure()
    title = (
        f"Paths among moving obstacles ({motion.get('kind', 'moving')}), k = 0..{log.steps}, "
        f"cores at k = {log.steps}"
    )
    ax = map_axes(fig, log, np.zeros((0, 0)), "", "Greys", top_view(log, title))
    ax.plot(*polylines(top(tracks)).T, color=TRACK_INK, linewidth=1.0, label="obstacle track")
    ax.plot(
        *top(tracks[0]).T, "o", color=TRACK_INK, markersize=4, markerfacecolor="none", ls="none"
    )
    legend_entry(ax, "obstacle at k = 0", marker="o", color=TRACK_INK, markerfacecolor="none")
    draw_journeys(ax, log)
    tick = tick_steps(log.steps)
    ticks = np.arange(tick, log.steps + 1, tick)
    for points in (tracks[ticks], log.positions[ticks]):
        ax.plot(*top(points).reshape(-1, 2).T, ".", color="black", markersize=3, ls="none")
    legend_entry(ax, f"every {tick} steps", marker=".", color="black")
    draw_goals(ax, log)
    draw_obstacles(ax, log, ink=TRACK_INK, centres=tracks[-1])
    add_legend(fig, ax)
    return fig


def discovery(sensing: SensingLog) -> tuple[np.ndarray, np.ndarray]:
    """(n,) the first pose each obstacle was sensed by any vehicle (-1: never), and (n,) the
    lowest-index vehicle that sensed it then."""
    first = sensing.discovered
    at_first = sensing.in_range[np.maximum(first, 0), :, np.arange(len(first))]  # (n, m)
    return first, at_first.argmax(axis=1)


def obstacle_states(sensing: SensingLog, first: np.ndarray) -> list[str]:
    """Per obstacle, which of STATES it is in at the last pose."""
    known = sensing.known[-1].any(axis=0)
    names = list(STATES)
    return [
        names[0] if k else names[1] if f >= 0 else names[2]
        for k, f in zip(known, first, strict=True)
    ]


def world_discovery(log: RunLog) -> Figure:
    """Where and when each obstacle was first sensed, and what the troop knew at the end."""
    assert log.sensing is not None, "drawn only when sensing is on"
    sensing = log.world.get("sensing", {})
    first, finder = discovery(log.sensing)
    fig = new_figure()
    title = (
        f"Obstacles discovered: {int((first >= 0).sum())} of {len(first)} "
        f"(range {sensing.get('range')}, memory {sensing.get('memory')})"
    )
    if log.obstacle_poses is None:
        ax = grey_map_axes(fig, log, title)
    else:  # the logged map is the obstacles' at pose 0 only
        ax = map_axes(fig, log, np.zeros((0, 0)), "", "Greys", top_view(log, title))
    draw_journeys(ax, log)
    draw_goals(ax, log)
    at = np.where(first >= 0, first, log.steps)  # never sensed: drawn where it ends
    centres = top(log.true_centres[at, np.arange(len(at))])  # (n, 2), from above in 3-D
    widths, core = log.world_array("obstacle_widths"), log.world["core_radius"]
    group = np.asarray(log.world["vehicle_group"])
    for j, state in enumerate(obstacle_states(log.sensing, first)):
        style, ink = STATES[state]
        radius = core * widths[j]
        ax.add_patch(Circle(tuple(centres[j]), radius, fill=False, ec=ink, ls=style))
        ax.annotate(
            f"k = {first[j]}" if first[j] >= 0 else "never",
            (centres[j, 0], centres[j, 1] + radius),
            xytext=(0, 2),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize=7,
            color=ink,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
        )
        if first[j] >= 0:
            seer = top(log.positions[first[j], finder[j]])
            colour = group_colour(int(group[finder[j]]))
            ax.plot(*np.stack([seer, centres[j]]).T, ":", color=colour, linewidth=1.0)
            ax.plot(*seer, "s", color=colour, markersize=4, markeredgecolor="black")
    legend_entry(ax, "sensed first from here", marker="s", color="grey", markeredgecolor="black")
    for state, (style, ink) in STATES.items():
        ax.plot([], [], ls=style, color=ink, label=f"core: {state}")
    add_legend(fig, ax)
    return fig


def world_figure_makers(log: RunLog) -> list[tuple[str, Callable[[], Figure]]]:
    """The figures this log has the data for: tracks when obstacles move, discovery with
    sensing."""
    makers: list[tuple[str, Callable[[], Figure]]] = []
    if log.obstacle_poses is not None:
        makers.append(("world_tracks", partial(world_tracks, log)))
    if log.sensing is not None:
        makers.append(("world_discovery", partial(world_discovery, log)))
    return makers
