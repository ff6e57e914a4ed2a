"""Figures of a run, from its log: the figures of section 5 of Sanyal et al. (2012) as PNGs.

    python -m pipelines.figures RUN [RUN ...]        # writes RUN/figures/*.png
    python -m pipelines.figures --table SWEEP/runs.parquet --metric success \
        --by planner.n_directions                    # writes SWEEP/figures/success_by_...png

| file | paper | what it shows |
|---|---|---|
| `fig2_start.png` | Fig. 2 | the vehicles at their starts, coloured by group, and their goals |
| `fig3_obstacles.png` | Fig. 3 | the obstacle function M_p (the logged grid), centres and cores |
| `fig4_goal_<g>.png` | Figs. 4/5 | the goal function w2 g of goal g, one file per goal |
| `fig6_paths.png` | Figs. 6/9 | the traced paths over the obstacle map, starts, ends and goals |
| `fig7_goal_term.png` | Fig. 7 | the goal term w2 g of the chosen direction per iteration |
| `fig8_composite.png` | Fig. 8 | the composite cost vectors per iteration, choices marked |

Maps are in workspace coordinates, y up, equal aspect. The goal function is recomputed from the
metadata (`goal_cost`, `w_goal`, the goal point) on the obstacle map's grid.

The sweep figure plots a metric of an aggregate table (one row per run; only rows with status
`complete` count) against a swept parameter: a boolean metric as a rate with its 95% Wilson
interval, a numeric one as a mean with its 95% t interval.

Drawn with matplotlib's object API (`Figure`, no pyplot): no display, no global state. Every file
is written through a temporary file and `os.replace`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.colors import PowerNorm
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.patheffects import withStroke
from scipy.special import stdtrit

from pipelines.files import write_atomically
from pipelines.read import LogError, RunLog, each_run, read_run

DPI = 150
MAP_SIZE = (7.0, 6.4)  # inches
TRACE_SIZE = (8.0, 4.5)
XY = ("x$_1$ (distance units)", "x$_2$ (distance units)")
ITERATION = "iteration k (steps)"
LINESTYLES = ("-", "--", ":", "-.")
Z95 = 1.959963984540054  # the standard normal's 97.5% quantile


class TableError(Exception):
    """An aggregate table that cannot be plotted: missing, unreadable or lacking a column."""


# --- shared drawing -----------------------------------------------------------------------------


def group_colour(group: int) -> tuple[float, float, float, float]:
    return colormaps["tab10"](group % 10)


def groups(log: RunLog) -> list[tuple[int, np.ndarray]]:
    """[(group, indices of its vehicles)] in group order."""
    group = np.asarray(log.world["vehicle_group"])
    return [(int(g), np.flatnonzero(group == g)) for g in np.unique(group)]


def new_figure(size: tuple[float, float] = MAP_SIZE) -> Figure:
    return Figure(figsize=size, layout="constrained")


def map_axes(
    fig: Figure, log: RunLog, field: np.ndarray, label: str, cmap: str, title: str
) -> Axes:
    """The map background: `field` (rows, cols; row 0 at the lowest y) over the workspace, with its
    colour bar; equal aspect, y up."""
    ax = fig.add_subplot()
    (x0, y0), (x1, y1) = log.world["workspace"]
    if field.size:
        image = ax.imshow(field, origin="lower", extent=(x0, x1, y0, y1), cmap=cmap)
        fig.colorbar(image, ax=ax, label=label, shrink=0.9)
    ax.set(xlim=(x0, x1), ylim=(y0, y1), aspect="equal", xlabel=XY[0], ylabel=XY[1], title=title)
    return ax


def grey_map_axes(fig: Figure, log: RunLog, title: str) -> Axes:
    """The obstacle map in grey: the backdrop of the figures that draw vehicles over it."""
    return map_axes(fig, log, log.obstacle_map, "M$_p$ (cost)", "Greys", title)


def draw_obstacles(ax: Axes, log: RunLog, ink: str) -> None:
    """Obstacle centres (white + edged in black, seen on any background) and cores (dashed
    circles of radius core_radius v_i, in `ink`)."""
    centres = log.world_array("obstacle_centres").reshape(-1, 2)
    core = log.world["core_radius"]
    widths = log.world_array("obstacle_widths")
    for i, (centre, width) in enumerate(zip(centres, widths, strict=True)):
        label = f"core ({core:g} v$_i$)" if i == 0 else None
        ax.add_patch(Circle(centre, core * width, fill=False, ec=ink, ls="--", lw=0.9, label=label))
    ax.plot(
        *centres.T,
        "+",
        color="white",
        markersize=9,
        markeredgewidth=1.5,
        linestyle="none",
        path_effects=[withStroke(linewidth=3, foreground="black")],
        label="obstacle centre",
    )


def draw_goals(ax: Axes, log: RunLog) -> None:
    """Goals as stars in the colour of the group heading there, with the tolerance circle; each
    vehicle's own target as a dot where targets are not the goal points themselves."""
    goals = log.world_array("goals").reshape(-1, 2)
    vehicle_goal = np.asarray(log.world["vehicle_goal"])
    group = np.asarray(log.world["vehicle_group"])
    tolerance = log.world["goal_tolerance"]
    targets = log.targets
    if not np.allclose(targets, goals[vehicle_goal]):
        for g, members in groups(log):
            ax.plot(*targets[members].T, ".", color=group_colour(g), markersize=2, ls="none")
        legend_entry(ax, "own target", marker=".", color="grey")
    for g, point in enumerate(goals):
        heading = group[vehicle_goal == g]
        colour = group_colour(heading[0]) if len(heading) else "grey"
        ax.plot(*point, "*", color=colour, markersize=16, markeredgecolor="black")
        if tolerance is not None:
            ax.add_patch(Circle(point, tolerance, fill=False, edgecolor=colour, linewidth=1.2))
    legend_entry(ax, "goal", marker="*", color="white", markeredgecolor="black", markersize=14)


def draw_vehicles(
    ax: Axes, log: RunLog, k: int, label: bool, size: float = 1.0, **style: Any
) -> None:
    """The vehicles at pose k, one colour per group (markers `size` times the default, smaller
    the more vehicles there are); labelled by group if `label`."""
    m = log.n_vehicles
    for g, members in groups(log):
        ax.plot(
            *log.positions[k, members].T,
            linestyle="none",
            color=group_colour(g),
            markersize=size * (8 if m <= 20 else max(1.5, 8 * np.sqrt(20 / m))),
            label=f"group {g} ({len(members)})" if label else None,
            **style,
        )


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
        handle.set_alpha(1.0)
        if isinstance(handle, Line2D):
            handle.set_linewidth(max(handle.get_linewidth(), 1.5))
            handle.set_markersize(max(handle.get_markersize(), 6))


def no_data(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center")


# --- one function per figure --------------------------------------------------------------------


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


# --- a run's figures ----------------------------------------------------------------------------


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


def save(fig: Figure, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, lambda partial_path: fig.savefig(partial_path, format="png", dpi=DPI))


def run_figures(path: str | Path) -> list[Path]:
    """Write the figures of the run at `path` (run folder or run.mcap) into its `figures/`."""
    log = read_run(path)
    folder = log.path.parent / "figures"
    try:
        makers = figure_makers(log)
        written = []
        for name, make in makers:
            save(make(), folder / f"{name}.png")
            written.append(folder / f"{name}.png")
    except KeyError as error:
        raise LogError(f"{log.path}: troop.world metadata lacks {error}") from error
    return written


# --- the sweep figure ---------------------------------------------------------------------------


def read_table(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise TableError(f"{path}: no such file")
    try:
        return pd.read_csv(path) if path.suffix == ".csv" else pd.read_parquet(path)
    except (OSError, ValueError) as error:
        raise TableError(f"{path}: not a readable table (parquet or CSV) ({error})") from error


def complete_rows(
    table: pd.DataFrame, metric: str, by: str, source: Path
) -> tuple[pd.DataFrame, bool]:
    """The complete runs' (by, metric) with a value, metric as float, and whether the metric is
    boolean. TableError if the table cannot give them."""
    for column in ("status", by, metric):
        if column not in table.columns:
            known = ", ".join(map(str, table.columns))
            raise TableError(f"{source}: no column {column!r} (columns: {known})")
    rows = table.loc[table["status"] == "complete", [by, metric]].dropna()
    if rows.empty:
        raise TableError(f"{source}: no complete run with a value of {metric!r} and {by!r}")
    kind = pd.api.types.infer_dtype(rows[metric], skipna=True)
    if kind not in ("boolean", "integer", "floating", "mixed-integer-float"):
        raise TableError(f"{source}: column {metric!r} is {kind}, not boolean or numeric")
    return rows.assign(**{metric: rows[metric].astype(float)}), kind == "boolean"


def wilson(successes: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """95% Wilson score interval of a binomial rate -> (low, high)."""
    rate = successes / n
    denominator = 1 + Z95**2 / n
    centre = (rate + Z95**2 / (2 * n)) / denominator
    half = Z95 * np.sqrt(rate * (1 - rate) / n + Z95**2 / (4 * n**2)) / denominator
    return centre - half, centre + half


def summarise(rows: pd.DataFrame, metric: str, by: str, boolean: bool) -> pd.DataFrame:
    """One row per value of `by`: n, mean (the rate for a boolean metric), low, high (95%)."""
    grouped = rows.groupby(by, sort=True)[metric]
    summary = grouped.agg(n="count", mean="mean", std="std")
    n, mean = summary["n"].to_numpy(float), summary["mean"].to_numpy()
    if boolean:
        low, high = wilson(mean * n, n)
    else:
        with np.errstate(invalid="ignore", divide="ignore"):
            half = stdtrit(n - 1, 0.975) * summary["std"].to_numpy() / np.sqrt(n)
        low, high = mean - half, mean + half
    return summary.assign(low=low, high=high)


def sweep_figure(rows: pd.DataFrame, metric: str, by: str, boolean: bool, note: str) -> Figure:
    """The metric's mean (a rate if boolean) per value of `by`, with 95% intervals; the count of
    runs under each tick. `note` says which runs are counted."""
    summary = summarise(rows, metric, by, boolean)
    index = summary.index
    numeric = pd.api.types.is_numeric_dtype(index) and not pd.api.types.is_bool_dtype(index)
    x = index.to_numpy(float) if numeric else np.arange(len(summary))
    mean = summary["mean"].to_numpy()
    error = np.nan_to_num(np.stack([mean - summary["low"], summary["high"] - mean]))
    fig = new_figure(TRACE_SIZE)
    ax = fig.add_subplot()
    ax.errorbar(x, mean, yerr=error, fmt="o-", capsize=4)
    statistic = "rate with 95% Wilson interval" if boolean else "mean with 95% t interval"
    ax.set(
        xlabel=f"{by} (n = runs per value)",
        ylabel=f"{metric} ({'rate' if boolean else 'mean'})",
        title=f"{metric} by {by}: {statistic}\n{note}",
    )
    if not numeric or len(x) <= 12:
        ticks = [f"{v:g}" if numeric else str(v) for v in index]
        ax.set_xticks(x, [f"{t}\nn={n}" for t, n in zip(ticks, summary["n"], strict=True)])
    if boolean:
        ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    return fig


def table_figure(table: Path, metric: str, by: str, out: Path | None = None) -> Path:
    """Write the sweep figure of `metric` against `by` from the aggregate table at `table`."""
    frame = read_table(table)
    rows, boolean = complete_rows(frame, metric, by, table)
    complete = int((frame["status"] == "complete").sum())
    note = f"{len(rows)} complete runs with a value ({complete} complete of {len(frame)} runs)"
    out = out or table.parent / "figures" / f"{metric}_by_{by}.png"
    save(sweep_figure(rows, metric, by, boolean, note), out)
    return out


# --- command line -------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.figures",
        description="Write the paper's figures (PNG) into RUN/figures/, or a sweep figure from an "
        "aggregate table (--table with --metric and --by).",
    )
    parser.add_argument("runs", nargs="*", type=Path, help="run folders or run.mcap files")
    parser.add_argument("--table", type=Path, help="aggregate table of a sweep (runs.parquet)")
    parser.add_argument("--metric", help="metric column to plot, e.g. success")
    parser.add_argument("--by", help="swept parameter column, e.g. planner.n_directions")
    parser.add_argument(
        "--out", type=Path, help="PNG path (default: TABLE_FOLDER/figures/METRIC_by_BY.png)"
    )
    args = parser.parse_args(argv)
    if not args.runs and args.table is None:
        parser.error("give run folders, or --table with --metric and --by")
    if args.table is not None and (args.metric is None or args.by is None):
        parser.error("--table needs --metric and --by")
    if args.table is None and (args.metric or args.by or args.out):
        parser.error("--metric, --by and --out go with --table")

    def work(path: Path) -> str:
        written = run_figures(path)
        return f"{written[0].parent}: {len(written)} figures"

    failed = each_run("figures", args.runs, work)
    if args.table is not None:
        try:
            print(table_figure(args.table, args.metric, args.by, args.out))
        except TableError as error:
            print(f"pipelines.figures: error: {error}", file=sys.stderr)
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
