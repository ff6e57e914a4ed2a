"""The figures of section 5 of Sanyal et al. (2012), one function per figure, from a run's log.

Maps are in workspace coordinates, y up, equal aspect. The goal function is recomputed from the
metadata (`goal_cost`, `w_goal`, the goal point) on the obstacle map's grid.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from matplotlib.colors import PowerNorm
from matplotlib.figure import Figure

from pipelines.drawing import (
    ITERATION,
    LINESTYLES,
    TRACE_SIZE,
    add_legend,
    draw_goals,
    draw_obstacles,
    draw_vehicles,
    emphasise,
    grey_map_axes,
    group_colour,
    groups,
    legend_entry,
    map_axes,
    new_figure,
    no_data,
)
from pipelines.read import RunLog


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
        for i, (x, y) in enumerate(log.positions[0]):
            ax.annotate(str(i), (x, y), xytext=(5, 5), textcoords="offset points", fontsize=8)
    draw_goals(ax, log)
    draw_obstacles(ax, log, ink="black")
    add_legend(fig, ax)
    return fig


def fig3_obstacles(log: RunLog) -> Figure:
    fig = new_figure()
    combine = "sum of peaks, eq. 12" if log.world["obstacle_combine"] == "sum" else "max of peaks"
    ax = map_axes(
        fig,
        log,
        log.obstacle_map,
        "M$_p$ (cost)",
        "viridis",
        f"Fig. 3: obstacle function M$_p$ ({combine})",
    )
    draw_obstacles(ax, log, ink="white")
    add_legend(fig, ax, facecolor="0.6")
    return fig


def goal_field(log: RunLog, goal: int) -> np.ndarray:
    """w2 g over the cell centres of the obstacle map's grid (200 x 200 without a map)."""
    rows, cols = log.obstacle_map.shape if log.obstacle_map.size else (200, 200)
    (x0, y0), (x1, y1) = log.world["workspace"]
    xs = x0 + (np.arange(cols) + 0.5) * (x1 - x0) / cols
    ys = y0 + (np.arange(rows) + 0.5) * (y1 - y0) / rows
    gx, gy = np.meshgrid(xs, ys)
    gx0, gy0 = log.world["goals"][goal]
    squared = (gx - gx0) ** 2 + (gy - gy0) ** 2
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
        f"Figs. 4/5: goal function of goal {goal} at ({point}), {kind}",
    )
    (x0, y0), (x1, y1) = w["workspace"]
    ax.contour(
        field,
        levels=10,
        origin="lower",
        extent=(x0, x1, y0, y1),
        colors="white",
        linewidths=0.5,
        alpha=0.6,
    )
    ax.plot(
        *w["goals"][goal],
        "*",
        color="white",
        markeredgecolor="black",
        markersize=16,
        linestyle="none",
        label=f"goal {goal}",
    )
    add_legend(fig, ax)
    return fig


def path_lines(positions: np.ndarray) -> np.ndarray:
    """(K+1, m, 2) -> (m (K+2), 2): every vehicle's path, separated by NaN rows (one line)."""
    paths = np.swapaxes(positions, 0, 1)
    gaps = np.full((paths.shape[0], 1, 2), np.nan)
    return np.concatenate([paths, gaps], axis=1).reshape(-1, 2)


def fig6_paths(log: RunLog) -> Figure:
    fig = new_figure()
    m = log.n_vehicles
    ax = grey_map_axes(
        fig, log, f"Figs. 6/9: paths of {m} vehicle{'s' * (m != 1)} over {log.steps} steps"
    )
    scale = min(1.0, np.sqrt(10 / m))  # thinner and fainter lines for a swarm
    for g, members in groups(log):
        ax.plot(
            *path_lines(log.positions[:, members]).T,
            color=group_colour(g),
            linewidth=1.4 * max(scale, 0.4),
            alpha=max(scale, 0.35),
            label=f"group {g} ({len(members)})",
        )
    draw_vehicles(ax, log, 0, label=False, marker="o", markerfacecolor="none")
    draw_vehicles(
        ax,
        log,
        -1,
        label=False,
        size=0.7,
        marker="o",
        markeredgecolor="black",
        markeredgewidth=0.5 if m <= 20 else 0,
    )
    legend_entry(ax, "start", marker="o", color="grey", markerfacecolor="none")
    legend_entry(ax, "end", marker="o", color="grey", markeredgecolor="black")
    draw_goals(ax, log)
    draw_obstacles(ax, log, ink="black")
    add_legend(fig, ax)
    return fig


def chosen_term(log: RunLog, term: str) -> np.ndarray:
    """(K, c): the logged term at the chosen direction of each step and cost vehicle."""
    values = log.costs[term]
    return np.take_along_axis(values, log.chosen[..., None], axis=2)[..., 0]


def fig7_goal_term(log: RunLog) -> Figure:
    fig = new_figure(TRACE_SIZE)
    ax = fig.add_subplot()
    ax.set(
        xlabel=ITERATION,
        ylabel="w$_2$ g at the chosen point (cost)",
        title="Fig. 7: goal term of the chosen direction per iteration",
    )
    if log.costs["goal"].size == 0:
        no_data(ax, "no cost vectors logged")
        return fig
    goal = chosen_term(log, "goal")
    group = np.asarray(log.world["vehicle_group"])
    per_vehicle = len(log.cost_vehicles) <= 12  # else thin lines, one legend entry per group
    seen: dict[int, int] = {}
    style: dict[str, Any]  # keyword arguments of Axes.plot
    for j, vehicle in enumerate(log.cost_vehicles):
        g = int(group[vehicle])
        rank = seen[g] = seen.get(g, -1) + 1  # the vehicle's place among its group's lines
        if per_vehicle:
            style = {"label": f"vehicle {vehicle} (group {g})", "ls": LINESTYLES[rank % 4]}
        else:
            style = {"label": f"group {g}" if rank == 0 else None, "lw": 0.4, "alpha": 0.3}
        ax.plot(goal[:, j], color=group_colour(g), **style)
    ax.set_xlim(0, max(log.steps - 1, 1))
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    emphasise(ax.legend(ncols=2 if per_vehicle and len(log.cost_vehicles) > 4 else 1, fontsize=8))
    return fig


def fig8_composite(log: RunLog, panels: int = 4) -> Figure:
    """Per cost vehicle (the first `panels`) a steps x directions heat map of the composite cost
    above its minimum at that step (the goal distance, which falls over the run, would otherwise
    swamp the shape of each vector), with the chosen direction marked."""
    shown = log.cost_vehicles[:panels]
    fig = new_figure((8.0, 1.0 + 2.2 * max(len(shown), 1)))
    fig.suptitle("Fig. 8: composite cost vectors per iteration (above each step's minimum)")
    composite = log.costs["composite"]
    if composite.size == 0:
        no_data(fig.add_subplot(), "no cost vectors logged")
        return fig
    relative = composite[:, : len(shown)] - composite[:, : len(shown)].min(axis=2, keepdims=True)
    angles = np.degrees(np.asarray(log.world["contour_angles"]))
    half = (angles[1] - angles[0]) / 2 if len(angles) > 1 else 180.0
    extent = (-0.5, log.steps - 0.5, angles[0] - half, angles[-1] + half)
    norm = PowerNorm(0.5, vmin=0.0, vmax=float(np.percentile(relative, 99.5)) or 1.0)
    axes = fig.subplots(len(shown), 1, sharex=True, squeeze=False)[:, 0]
    group = np.asarray(log.world["vehicle_group"])
    for j, (ax, vehicle) in enumerate(zip(axes, shown, strict=True)):
        image = ax.imshow(
            relative[:, j].T,
            origin="lower",
            extent=extent,
            aspect="auto",
            cmap="magma",
            norm=norm,
            interpolation="nearest",
        )
        ax.plot(angles[log.chosen[:, j]], ".", color="cyan", markersize=1.5, label="chosen")
        ax.set(ylabel="θ$_m$ (degrees)", yticks=np.arange(0, 361, 90), ylim=extent[2:])
        ax.set_title(f"vehicle {vehicle} (group {group[vehicle]})", fontsize=9, loc="left")
    axes[-1].set_xlabel(ITERATION)
    axes[0].legend(
        loc="lower right", bbox_to_anchor=(1, 1), fontsize=8, markerscale=6, frameon=False
    )
    fig.colorbar(image, ax=axes, label="composite minus step minimum (cost)", extend="max")
    return fig


def figure_makers(log: RunLog) -> list[tuple[str, Callable[[], Figure]]]:
    goals = [(f"fig4_goal_{g}", partial(fig4_goal, log, g)) for g in range(len(log.world["goals"]))]
    return [
        ("fig2_start", partial(fig2_start, log)),
        ("fig3_obstacles", partial(fig3_obstacles, log)),
        *goals,
        ("fig6_paths", partial(fig6_paths, log)),
        ("fig7_goal_term", partial(fig7_goal_term, log)),
        ("fig8_composite", partial(fig8_composite, log)),
    ]
