"""Figs. 7 and 8 of Sanyal et al. (2012): the logged cost vectors of every iteration, per cost
vehicle (the first four): Fig. 7 the goal term's vector Gg(m) = w2 g(X_s(theta_m)) over the
contour, Fig. 8 the composite Ggo(m) (obstacles + goal + neighbours). Each vehicle's arrival
(the first pose within its goal tolerance) is marked on the iteration axis.

The contour's axis is theta_m in degrees in the plane; in 3-D, where the directions are points
of a Fibonacci lattice on the sphere and no angle orders them, it is the direction index m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from pipelines.colour_scales import colour_bar, power_scale
from pipelines.drawing import ARRIVAL, ITERATION, arrivals, mark_arrival, new_figure, no_data
from pipelines.read import RunLog

PANELS = 4  # cost vehicles drawn, one panel each
THETA = "θ$_m$ (degrees)"


@dataclass(frozen=True)
class ContourAxis:
    """Where the figures put the contour's N directions along one of their axes."""

    values: np.ndarray  # (N,) the place of direction m on the axis
    label: str  # short: a panel's axis label
    limits: tuple[float, float]
    ticks: np.ndarray | None  # None: whole numbers, as many as fit
    note: str = ""  # what the directions are, where the label does not say it

    def place(self, axis: Axis) -> None:
        """The ticks of the directions on `axis`."""
        if self.ticks is None:
            axis.set_major_locator(MaxNLocator(integer=True))
        else:
            axis.set_ticks(self.ticks)

    def titled(self, title: str) -> str:
        """A figure's title, with a line saying what the directions are if the label does not."""
        return f"{title}\n{self.note}" if self.note else title


def contour_axis(log: RunLog) -> ContourAxis:
    """theta_m in degrees (`contour_angles`, the plane), or the index m of the directions
    (`contour_directions`, 3-D)."""
    if "contour_angles" in log.world:
        degrees = np.degrees(np.asarray(log.world["contour_angles"]))
        return ContourAxis(degrees, THETA, (0, 360), np.arange(0, 361, 90))
    n = len(log.world["contour_directions"])
    note = f"directions m of N = {n}: a Fibonacci lattice on the sphere"
    return ContourAxis(np.arange(n, dtype=float), "direction index m", (0, n - 1), None, note)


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
    contour = contour_axis(log)
    fig, axes = vehicle_panels(
        log,
        contour.titled("Fig. 7: goal vectors w$_2$ g over the contour, one line per iteration"),
        "goal",
    )
    along = contour.values  # (N,) each direction's place on the x axis
    iteration = Normalize(0, log.steps)  # up to the final pose K, where a vehicle may arrive
    arrived_at = arrivals(log)[log.cost_vehicles]
    for j, ax in enumerate(axes):
        goal = log.costs["goal"][:, j]  # (K, N)
        curves = np.stack(np.broadcast_arrays(along[None, :], goal), axis=-1)  # (K, N, 2)
        lines = LineCollection(list(curves), cmap="viridis", norm=iteration, linewidths=0.8)
        lines.set_array(np.arange(len(goal)))
        ax.add_collection(lines)
        k = int(arrived_at[j])
        if 0 <= k < len(goal):  # a vehicle arrived at the final pose K has no vector there
            ax.plot(along, goal[k], label="arrival", **ARRIVAL)
        ax.autoscale_view()
        ax.set(ylabel="w$_2$ g (cost)", xlim=contour.limits)
        contour.place(ax.xaxis)
        panel_title(ax, log, j, k)
        mark_arrival(colour_bar(fig, lines, ax, ITERATION, pad=0.01).ax, k, vertical=False)
    if axes:
        axes[-1].set_xlabel(f"contour point X$_s$ at {contour.label}")
        arrival_legend(axes[0], arrived_at[: len(axes)])
    return fig


def fig8_composite(log: RunLog) -> Figure:
    """Per cost vehicle a steps x directions heat map of the composite cost above its minimum at
    that step (the goal distance, which falls over the run, would otherwise swamp the shape of
    each vector), with the chosen direction and the vehicle's arrival marked."""
    contour = contour_axis(log)
    fig, axes = vehicle_panels(
        log,
        contour.titled("Fig. 8: composite cost vectors per iteration (above each step's minimum)"),
        "composite",
    )
    if not axes:
        return fig
    composite = log.costs["composite"][:, : len(axes)]
    relative = composite - composite.min(axis=2, keepdims=True)
    along = contour.values  # (N,) each direction's place on the y axis
    half = (along[1] - along[0]) / 2 if len(along) > 1 else 180.0
    extent = (-0.5, log.steps - 0.5, along[0] - half, along[-1] + half)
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
        ax.plot(along[log.chosen[:, j]], ".", color="cyan", markersize=1.5, label="chosen")
        mark_arrival(ax, int(arrived_at[j]))
        ax.set_ylabel(contour.label)
        contour.place(ax.yaxis)
        ax.set_ylim(extent[2:])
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
