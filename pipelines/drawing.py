"""Drawing shared by the figures: the map backdrop, obstacles, goals, vehicles, paths, legends
and the step each vehicle arrived.

Maps are of the plane x-y: the workspace itself in 2-D; in 3-D the view from above (`top`:
points projected onto x-y, obstacles and goals as the circles of their radius there, their
heights written beside them), the obstacle map being a horizontal slice at one height.

matplotlib's object API (`Figure`, no pyplot): no display, no global state.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.patheffects import withStroke

from pipelines.colour_scales import LINEAR, ColourScale, colour_bar
from pipelines.metrics import arrival_steps
from pipelines.read import RunLog
from troop.atomic import write_atomically
from troop.log_contract import WORLD_MAP_HEIGHT
from troop.log_contract import group_colour as group_rgb

DPI = 150
MAP_SIZE = (7.0, 6.4)  # inches
TRACE_SIZE = (8.0, 4.5)
XY = ("x$_1$ (distance units)", "x$_2$ (distance units)")
ITERATION = "iteration k (steps)"
LINESTYLES = ("-", "--", ":", "-.")
ARRIVAL: dict[str, Any] = {"color": "red", "linestyle": "--", "linewidth": 1.5}  # arrival marks
HEIGHT: dict[str, Any] = {  # a height written beside a point seen from above (3-D)
    "fontsize": 6.5,
    "va": "center",
    "zorder": 1.5,  # above the circles, below the vehicles and paths
    "bbox": {"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7},
}


def group_colour(group: int) -> tuple[float, float, float, float]:
    """RGBA of a group: the log contract's palette (matplotlib's tab10), as in the recordings."""
    r, g, b = (channel / 255 for channel in group_rgb(group))
    return (r, g, b, 1.0)


def groups(log: RunLog) -> list[tuple[int, np.ndarray]]:
    """[(group, indices of its vehicles)] in group order."""
    group = np.asarray(log.world["vehicle_group"])
    return [(int(g), np.flatnonzero(group == g)) for g in np.unique(group)]


def new_figure(size: tuple[float, float] = MAP_SIZE) -> Figure:
    return Figure(figsize=size, layout="constrained")


def top(points: np.ndarray) -> np.ndarray:
    """(..., D) points -> (..., 2) their x and y: the points themselves in the plane, the view
    from above in 3-D."""
    return points[..., :2]


def plane_extent(log: RunLog) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1): the workspace's bounds in x and y."""
    lower, upper = log.world["workspace"]
    return lower[0], upper[0], lower[1], upper[1]


def top_view(log: RunLog, title: str) -> str:
    """A map's title, saying in 3-D that the map is the view from above."""
    if log.dims == 2:
        return title
    return f"{title}\ntop view (x-y projection; heights z beside obstacles and goals)"


def map_slice(log: RunLog, title: str) -> str:
    """A title of the obstacle map or a field on its grid, naming in 3-D the slice's height."""
    if log.dims == 2:
        return title
    return f"{title}\nhorizontal slice at z = {log.world[WORLD_MAP_HEIGHT]:g}"


def backdrop(log: RunLog) -> np.ndarray:
    """The obstacle map under the figures that draw vehicles: M_p in the plane; none in 3-D,
    where a slice at one height would hide every obstacle off it from a top view."""
    return log.obstacle_map if log.dims == 2 else np.zeros((0, 0), np.float32)


def workspace_frame(ax: Axes, log: RunLog) -> None:
    """Workspace coordinates on `ax`: its bounds, equal aspect, y up, the axis labels."""
    x0, x1, y0, y1 = plane_extent(log)
    ax.set(xlim=(x0, x1), ylim=(y0, y1), aspect="equal", xlabel=XY[0], ylabel=XY[1])


def map_axes(
    fig: Figure,
    log: RunLog,
    field: np.ndarray,
    label: str,
    cmap: str,
    title: str,
    scale: ColourScale = LINEAR,
) -> Axes:
    """The map background: `field` (rows, cols; row 0 at the lowest y) over the workspace, with its
    colour bar in `scale`; equal aspect, y up."""
    ax = fig.add_subplot()
    if field.size:
        extent = plane_extent(log)
        image = ax.imshow(field, origin="lower", extent=extent, cmap=cmap, norm=scale.norm)
        colour_bar(fig, image, ax, label, scale, shrink=0.9)
    workspace_frame(ax, log)
    ax.set_title(title)
    return ax


def grey_map_axes(fig: Figure, log: RunLog, title: str) -> Axes:
    """The obstacle map in grey: the backdrop of the figures that draw vehicles over it (none in
    3-D: `backdrop`), the title saying so of a top view."""
    return map_axes(fig, log, backdrop(log), "M$_p$ (cost)", "Greys", top_view(log, title))


def draw_contours(ax: Axes, log: RunLog, field: np.ndarray, colour: str) -> None:
    """Ten iso-lines of `field` (rows, cols; row 0 at the lowest y) over the workspace; none for a
    constant field."""
    if not field.size or field.min() == field.max():
        return
    extent = plane_extent(log)
    style: dict[str, Any] = {"colors": colour, "linewidths": 0.5, "alpha": 0.6}
    ax.contour(field, levels=10, origin="lower", extent=extent, **style)


def draw_obstacles(ax: Axes, log: RunLog, ink: str, centres: np.ndarray | None = None) -> None:
    """Obstacle centres (white + edged in black, seen on any background) and cores (dashed
    circles of radius core_radius v_i, in `ink`), at `centres` (n, D) (default: at pose 0); in
    3-D seen from above, each with its height."""
    if centres is None:
        centres = log.points("obstacle_centres")
    core = log.world["core_radius"]
    widths = log.world_array("obstacle_widths")
    for i, (centre, width) in enumerate(zip(top(centres), widths, strict=True)):
        label = f"core ({core:g} v$_i$)" if i == 0 else None
        ax.add_patch(
            Circle(tuple(centre), core * width, fill=False, ec=ink, ls="--", lw=0.9, label=label)
        )
    write_heights(ax, centres, core * widths)
    ax.plot(
        *top(centres).T,
        "+",
        color="white",
        markersize=9,
        markeredgewidth=1.5,
        linestyle="none",
        path_effects=[withStroke(linewidth=3, foreground="black")],
        label="obstacle centre",
    )


def write_heights(ax: Axes, points: np.ndarray, radii: np.ndarray) -> None:
    """In 3-D, beside each of the (p, 3) points seen from above, its height z, at the right of
    its circle of radius (p,) `radii`; nothing in the plane."""
    if points.shape[-1] == 2:
        return
    for (x, y, z), radius in zip(points, radii, strict=True):
        ax.annotate(
            f"z {z:.1f}", (x + radius, y), xytext=(2, 0), textcoords="offset points", **HEIGHT
        )


def draw_goals(ax: Axes, log: RunLog) -> None:
    """Goals as stars in the colour of the group heading there, with the tolerance circle; each
    vehicle's own target as a dot where targets are not the goal points themselves."""
    goals = log.points("goals")
    vehicle_goal = np.asarray(log.world["vehicle_goal"])
    group = np.asarray(log.world["vehicle_group"])
    tolerance = log.world["goal_tolerance"]
    targets = log.targets
    if not np.allclose(targets, goals[vehicle_goal]):
        for g, members in groups(log):
            ax.plot(*top(targets[members]).T, ".", color=group_colour(g), markersize=2, ls="none")
        legend_entry(ax, "own target", marker=".", color="grey")
    for g, point in enumerate(goals):
        heading = group[vehicle_goal == g]
        colour = group_colour(heading[0]) if len(heading) else "grey"
        ax.plot(*top(point), "*", color=colour, markersize=16, markeredgecolor="black")
        if tolerance is not None:
            ax.add_patch(
                Circle(tuple(top(point)), tolerance, fill=False, edgecolor=colour, linewidth=1.2)
            )
    write_heights(ax, goals, np.full(len(goals), tolerance or 0.0))
    legend_entry(ax, "goal", marker="*", color="white", markeredgecolor="black", markersize=14)


def draw_vehicles(
    ax: Axes, log: RunLog, k: int, label: bool, size: float = 1.0, **style: Any
) -> None:
    """The vehicles at pose k, one colour per group (markers `size` times the default, smaller
    the more vehicles there are); labelled by group if `label`."""
    m = log.n_vehicles
    for g, members in groups(log):
        ax.plot(
            *top(log.positions[k, members]).T,
            linestyle="none",
            color=group_colour(g),
            markersize=size * (8 if m <= 20 else max(1.5, 8 * np.sqrt(20 / m))),
            label=f"group {g} ({len(members)})" if label else None,
            **style,
        )


def polylines(points: np.ndarray) -> np.ndarray:
    """(K+1, p, 2) p paths over K+1 poses -> (p (K+2), 2): one line, the paths separated by NaN
    rows (one plot call for any number of paths)."""
    paths = np.swapaxes(points, 0, 1)
    gaps = np.full((paths.shape[0], 1, 2), np.nan)
    return np.concatenate([paths, gaps], axis=1).reshape(-1, 2)


def draw_paths(ax: Axes, log: RunLog, last: int) -> None:
    """Every vehicle's path over poses 0..last, one line per group in its colour (thinner and
    fainter for a swarm)."""
    scale = min(1.0, np.sqrt(10 / log.n_vehicles))
    for g, members in groups(log):
        ax.plot(
            *polylines(top(log.positions[: last + 1, members])).T,
            color=group_colour(g),
            linewidth=1.4 * max(scale, 0.4),
            alpha=max(scale, 0.35),
            label=f"group {g} ({len(members)})",
        )


def draw_journeys(ax: Axes, log: RunLog) -> None:
    """Every vehicle's whole path in its group's colour, its start (hollow) and end (filled)."""
    draw_paths(ax, log, log.steps)
    draw_vehicles(ax, log, 0, label=False, marker="o", markerfacecolor="none")
    draw_vehicles(
        ax,
        log,
        -1,
        label=False,
        size=0.7,
        marker="o",
        markeredgecolor="black",
        markeredgewidth=0.5 if log.n_vehicles <= 20 else 0,
    )
    legend_entry(ax, "start", marker="o", color="grey", markerfacecolor="none")
    legend_entry(ax, "end", marker="o", color="grey", markeredgecolor="black")


def arrivals(log: RunLog) -> np.ndarray:
    """(m,) the pose k at which each vehicle arrived (first within goal tolerance; the metrics'
    definition), -1 if it did not or the run has no tolerance."""
    distance = np.linalg.norm(log.positions - log.targets[None], axis=-1)
    return arrival_steps(distance, log.world["goal_tolerance"])


def mark_arrival(ax: Axes, k: int, vertical: bool = True) -> None:
    """The iteration k at which a vehicle arrived, as a red dashed line across `ax` (vertical
    for an iteration axis along x, horizontal along y); nothing when it did not arrive (k < 0)."""
    if k < 0:
        return
    line = ax.axvline if vertical else ax.axhline
    line(k, label="arrival", **ARRIVAL)


def legend_entry(ax: Axes, label: str, **style: Any) -> None:
    """A legend entry without data, for marks whose colour is per group on the map."""
    ax.plot([], [], linestyle="none", label=label, **style)


def add_legend(fig: Figure, ax: Axes, facecolor: str = "white") -> None:
    """The legend of `ax` below it."""
    handles, labels = ax.get_legend_handles_labels()
    ncols = min(len(labels), 4)
    legend = fig.legend(
        handles, labels, loc="outside lower center", ncols=ncols, facecolor=facecolor
    )
    emphasise(legend)


def emphasise(legend: Legend) -> None:
    """Draw a legend's faint and thin artists opaque and visible."""
    for handle in legend.legend_handles:
        if handle is None:  # an entry without a legend handler: nothing drawn to emphasise
            continue
        handle.set_alpha(1.0)
        if isinstance(handle, Line2D):
            handle.set_linewidth(max(handle.get_linewidth(), 1.5))
            handle.set_markersize(max(handle.get_markersize(), 6))


def no_data(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center")


def save(fig: Figure, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, lambda partial_path: fig.savefig(partial_path, format="png", dpi=DPI))
