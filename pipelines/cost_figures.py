"""Figs. 7 and 8 of Sanyal et al. (2012): the logged cost vectors of every iteration, per cost
vehicle (the first four): Fig. 7 the goal term's vector Gg(m) = w2 g(X_s(theta_m)) over the
contour, Fig. 8 the composite Ggo(m) (obstacles + goal + neighbours). Each vehicle's arrival
(the first pose within its goal tolerance) is marked on the iteration axis.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from pipelines.colour_scales import colour_bar, power_scale
from pipelines.drawing import ARRIVAL, ITERATION, arrivals, mark_arrival, new_figure, no_data
from pipelines.read import RunLog

PANELS = 4  # cost vehicles drawn, one panel each
THETA = "θ$_m$ (degrees)"


def vehicle_panels(log: RunLog, title: str, term: str) -> tuple[Figure, list[Axes]]:
    """A figure of one panel per shown cost vehicle (none, with a note, without cost vectors)."""
    shown = len(log.cost_vehicles[:PANELS])
    fig = new_figure((8.0, 1.0 + 2.2 * max(shown, 1)))
    fig.suptitle(title)
    if log.costs[term].size == 0:
        no_data(fig.add_subplot(), "no cost vectors logged")
        return fig, []
    return fig, list(fig.subplots(shown, 1, sharex=True, squeeze=False)[:, 0])


def panel_title(ax: Axes, log: RunLog, j: int, arrived_at: int) -> None:
    vehicle = int(log.cost_vehicles[j])
    group = log.world["vehicle_group"][vehicle]
    arrival = f"arrived at k = {arrived_at}" if arrived_at >= 0 else "not arrived"
    if log.world["goal_tolerance"] is None:
        arrival = "no goal tolerance: arrival not judged"
    ax.set_title(f"vehicle {vehicle} (group {group}), {arrival}", fontsize=9, loc="left")


def arrival_legend(ax: Axes, arrived_at: np.ndarray, *entries: Line2D) -> None:
    """The legend above the top panel: `entries`, then the arrival mark if a shown vehicle
    arrived."""
    arrival = [Line2D([], [], label="arrival", **ARRIVAL)] if (arrived_at >= 0).any() else []
    handles = [*entries, *arrival]
    if not handles:
        return
    ax.legend(
        handles=handles,
        loc="lower right",
        bbox_to_anchor=(1, 1),
        ncols=len(handles),
        fontsize=8,
        markerscale=2,
        frameon=False,
    )


def fig7_goal_vectors(log: RunLog) -> Figure:
    """Per cost vehicle, its logged goal vector w2 g(X_s(theta_m)) over the contour, one line per
    iteration k coloured by k ("output vector from goal optimizing function for every
    iteration"); its arrival marked on its iteration colour bar, and the vector it holds from
    then on drawn dashed."""
    fig, axes = vehicle_panels(
        log, "Fig. 7: goal vectors w$_2$ g over the contour, one line per iteration", "goal"
    )
    degrees = np.degrees(np.asarray(log.world["contour_angles"]))
    iteration = Normalize(0, log.steps)  # up to the final pose K, where a vehicle may arrive
    arrived_at = arrivals(log)[log.cost_vehicles]
    for j, ax in enumerate(axes):
        goal = log.costs["goal"][:, j]  # (K, N)
        curves = np.stack(np.broadcast_arrays(degrees[None, :], goal), axis=-1)  # (K, N, 2)
        lines = LineCollection(list(curves), cmap="viridis", norm=iteration, linewidths=0.8)
        lines.set_array(np.arange(len(goal)))
        ax.add_collection(lines)
        k = int(arrived_at[j])
        if 0 <= k < len(goal):  # a vehicle arrived at the final pose K has no vector there
            ax.plot(degrees, goal[k], label="arrival", **ARRIVAL)
        ax.autoscale_view()
        ax.set(ylabel="w$_2$ g (cost)", xlim=(0, 360), xticks=np.arange(0, 361, 90))
        panel_title(ax, log, j, k)
        mark_arrival(colour_bar(fig, lines, ax, ITERATION, pad=0.01).ax, k, vertical=False)
    if axes:
        axes[-1].set_xlabel(f"contour point X$_s$ at {THETA}")
        arrival_legend(axes[0], arrived_at[: len(axes)])
    return fig


def fig8_composite(log: RunLog) -> Figure:
    """Per cost vehicle a steps x directions heat map of the composite cost above its minimum at
    that step (the goal distance, which falls over the run, would otherwise swamp the shape of
    each vector), with the chosen direction and the vehicle's arrival marked."""
    fig, axes = vehicle_panels(
        log, "Fig. 8: composite cost vectors per iteration (above each step's minimum)", "composite"
    )
    if not axes:
        return fig
    composite = log.costs["composite"][:, : len(axes)]
    relative = composite - composite.min(axis=2, keepdims=True)
    angles = np.degrees(np.asarray(log.world["contour_angles"]))
    half = (angles[1] - angles[0]) / 2 if len(angles) > 1 else 180.0
    extent = (-0.5, log.steps - 0.5, angles[0] - half, angles[-1] + half)
    scale = power_scale(relative, 0.5, 99.5)
    arrived_at = arrivals(log)[log.cost_vehicles]
    for j, ax in enumerate(axes):
        image = ax.imshow(
            relative[:, j].T,
            origin="lower",
            extent=extent,
            aspect="auto",
            cmap="magma",
            norm=scale.norm,
            interpolation="nearest",
        )
        ax.plot(angles[log.chosen[:, j]], ".", color="cyan", markersize=1.5, label="chosen")
        mark_arrival(ax, int(arrived_at[j]))
        ax.set(ylabel=THETA, yticks=np.arange(0, 361, 90), ylim=extent[2:])
        ax.set_xlim(-0.5, log.steps + 0.5)  # to the final pose K, where a vehicle may arrive
        panel_title(ax, log, j, int(arrived_at[j]))
    axes[-1].set_xlabel(ITERATION)
    arrival_legend(
        axes[0],
        arrived_at[: len(axes)],
        Line2D([], [], ls="none", marker=".", color="cyan", label="chosen"),
    )
    colour_bar(fig, image, axes, "composite minus step minimum (cost)", scale)
    return fig
