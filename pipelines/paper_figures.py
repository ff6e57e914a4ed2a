"""The figures of section 5 of Sanyal et al. (2012), one function per figure, from a run's log:
the maps (Figs. 2-6 and 9) here, the cost vectors per iteration (Figs. 7, 8) in
`pipelines.cost_figures`.

Maps are in workspace coordinates, y up, equal aspect. The goal function is recomputed from the
metadata (`goal_cost`, `w_goal`, the goal point) on the obstacle map's grid. In 3-D the maps of
the troop (Figs. 2, 6 and 9) are top views (`pipelines.drawing.top`), those of a field (Figs. 3
and 4) the horizontal slice at the obstacle map's height.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
from matplotlib.figure import Figure

from pipelines.colour_scales import log_scale
from pipelines.cost_figures import fig7_goal_vectors, fig8_composite
from pipelines.drawing import (
    add_legend,
    arrivals,
    backdrop,
    draw_contours,
    draw_goals,
    draw_journeys,
    draw_obstacles,
    draw_paths,
    draw_vehicles,
    grey_map_axes,
    legend_entry,
    map_axes,
    map_slice,
    new_figure,
    plane_extent,
    top,
    top_view,
    workspace_frame,
)
from pipelines.read import CONTOURS, RunLog
from troop.log_contract import WORLD_MAP_HEIGHT

MAP_LOG_FLOOR = 1e-4  # Fig. 3's log scale spans 4 decades below the highest peak


def fig2_start(log: RunLog) -> Figure:
    fig = new_figure()
    m = log.n_vehicles
    ax = grey_map_axes(
        fig,
        log,
        "Fig. 2: the vehicle at its starting point"
        if m == 1
        else f"Fig. 2: {m} vehicles at their starting points",
    )
    draw_vehicles(
        ax,
        log,
        0,
        label=True,
        marker="o",
        markeredgecolor="black",
        markeredgewidth=0.5 if m <= 20 else 0,
    )
    if m <= 10:
        for i, start in enumerate(log.positions[0]):
            label = str(i) if log.dims == 2 else f"{i}: z {start[2]:.1f}"
            ax.annotate(
                label, tuple(start[:2]), xytext=(5, 5), textcoords="offset points", fontsize=8
            )
    draw_goals(ax, log)
    draw_obstacles(ax, log, ink="black")
    add_legend(fig, ax)
    return fig


def sampled(log: RunLog) -> bool:
    """Whether the log's planner samples a contour: the paper's, whose goal function and cost
    vectors Figs. 4, 7 and 8 show (another planner's troop.world names its `decision`)."""
    return any(key in log.world for key in CONTOURS)


def skipped_figures(log: RunLog) -> str | None:
    """The line that says which figures a log of a planner without a contour has not."""
    if sampled(log):
        return None
    kind = log.world.get("decision", {}).get("kind", "unknown")
    return (
        "fig4, fig7 and fig8 skipped: they show a contour planner's goal function and cost "
        f"vectors; this run's planner logs decisions of kind {kind!r}"
    )


def obstacle_function(log: RunLog) -> tuple[str, str]:
    """Fig. 3's colour bar label and title: M_p, or the planner's own obstacle field."""
    if sampled(log):
        combine = (
            "sum of peaks, eq. 12" if log.world["obstacle_combine"] == "sum" else "max of peaks"
        )
        return "M$_p$ (cost)", f"obstacle function M$_p$ ({combine})"
    field = log.world.get("obstacle_field", "the planner's")
    return "obstacle potential (cost)", f"obstacle potential ({field})"


def fig3_obstacles(log: RunLog) -> Figure:
    fig = new_figure()
    label, function = obstacle_function(log)
    ax = map_axes(
        fig,
        log,
        log.obstacle_map,
        label,
        "viridis",
        map_slice(log, f"Fig. 3: {function}"),
        log_scale(log.obstacle_map, MAP_LOG_FLOOR),
    )
    draw_obstacles(ax, log, ink="white")
    add_legend(fig, ax, facecolor="0.6")
    return fig


def grid_points(log: RunLog) -> np.ndarray:
    """(rows, cols, D) the cell centres of the obstacle map's grid (200 x 200 without a map),
    in 3-D at the height of its slice."""
    rows, cols = log.obstacle_map.shape if log.obstacle_map.size else (200, 200)
    x0, x1, y0, y1 = plane_extent(log)
    xs = x0 + (np.arange(cols) + 0.5) * (x1 - x0) / cols
    ys = y0 + (np.arange(rows) + 0.5) * (y1 - y0) / rows
    coordinates = list(np.meshgrid(xs, ys))
    if log.dims == 3:
        coordinates.append(np.full_like(coordinates[0], log.world[WORLD_MAP_HEIGHT]))
    return np.stack(coordinates, axis=-1)


def goal_field(log: RunLog, goal: int) -> np.ndarray:
    """(rows, cols) w2 g over the cell centres of the obstacle map's grid (`grid_points`)."""
    offsets = grid_points(log) - log.points("goals")[goal]
    squared = (offsets**2).sum(axis=-1)
    g = squared if log.world["goal_cost"] == "squared" else np.sqrt(squared)
    return log.world["w_goal"] * g


def fig4_goal(log: RunLog, goal: int) -> Figure:
    fig = new_figure()
    w = log.world
    kind = "squared distance" if w["goal_cost"] == "squared" else "distance"
    point = ", ".join(f"{v:g}" for v in w["goals"][goal])
    field = goal_field(log, goal)
    ax = map_axes(
        fig,
        log,
        field,
        f"w$_2$ g (cost; w$_2$ = {w['w_goal']:g})",
        "cividis",
        map_slice(log, f"Figs. 4/5: goal function of goal {goal} at ({point}), {kind}"),
    )
    draw_contours(ax, log, field, "white")
    ax.plot(
        *top(log.points("goals")[goal]),
        "*",
        color="white",
        markeredgecolor="black",
        markersize=16,
        linestyle="none",
        label=f"goal {goal}",
    )
    add_legend(fig, ax)
    return fig


def snapshot_poses(steps: int, panels: int) -> np.ndarray:
    """The poses Fig. 6 shows: `panels` evenly spaced k up to K, the last one K (fewer, distinct,
    for a run of fewer steps; [0] for K = 0)."""
    return np.unique(np.ceil(np.linspace(0, steps, panels + 1)[1:]).astype(int))


def fig6_online(log: RunLog, panels: int = 4) -> Figure:
    """The online tracing: the paths as traced so far and the vehicles at `panels` poses k."""
    poses = snapshot_poses(log.steps, panels)
    cols = min(len(poses), 2)
    rows = -(-len(poses) // cols)
    fig = new_figure((4.4 * cols + 0.4, 4.2 * rows + 1.4))
    m = log.n_vehicles
    fig.suptitle(
        top_view(log, f"Fig. 6: online tracing of the paths of {m} vehicle{'s' * (m != 1)}")
    )
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    arrived_at, edge = arrivals(log), 0.5 if m <= 20 else 0
    for ax, k in zip(axes, poses, strict=False):
        draw_paths(ax, log, k)
        draw_vehicles(ax, log, k, False, marker="o", mec="black", mew=edge)
        draw_goals(ax, log)
        draw_obstacles(ax, log, ink="black")
        workspace_frame(ax, log)
        title = f"k = {k}"
        if log.world["goal_tolerance"] is not None:  # else arrival is not judged
            title += f": {((arrived_at >= 0) & (arrived_at <= k)).sum()} of {m} arrived"
        ax.set_title(title, fontsize=10)
        ax.label_outer()
    for ax in axes[len(poses) :]:
        fig.delaxes(ax)
    legend_entry(axes[0], "vehicle at k", marker="o", color="grey", markeredgecolor="black")
    add_legend(fig, axes[0])
    return fig


def fig9_paths(log: RunLog) -> Figure:
    """The final paths over the obstacle map (grey, with its iso-lines), the starts, the ends and
    the goals."""
    fig = new_figure()
    m = log.n_vehicles
    ax = grey_map_axes(
        fig, log, f"Fig. 9: final paths of {m} vehicle{'s' * (m != 1)} over {log.steps} steps"
    )
    draw_contours(ax, log, backdrop(log), "0.3")
    draw_journeys(ax, log)
    draw_goals(ax, log)
    draw_obstacles(ax, log, ink="black")
    add_legend(fig, ax)
    return fig


def figure_makers(log: RunLog) -> list[tuple[str, Callable[[], Figure]]]:
    """The figures of `log`: Figs. 4, 7 and 8 only for a contour planner (`skipped_figures`)."""
    goals = [(f"fig4_goal_{g}", partial(fig4_goal, log, g)) for g in range(len(log.world["goals"]))]
    costs = [
        ("fig7_goal_vectors", partial(fig7_goal_vectors, log)),
        ("fig8_composite", partial(fig8_composite, log)),
    ]
    return [
        ("fig2_start", partial(fig2_start, log)),
        ("fig3_obstacles", partial(fig3_obstacles, log)),
        *(goals if sampled(log) else []),
        ("fig6_online", partial(fig6_online, log)),
        ("fig9_paths", partial(fig9_paths, log)),
        *(costs if sampled(log) else []),
    ]
