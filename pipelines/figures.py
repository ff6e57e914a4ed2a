r"""Figures of a run, from its log: the figures of section 5 of Sanyal et al. (2012) as PNGs.

    python -m pipelines.figures RUN [RUN ...]        # writes RUN/figures/*.png
    python -m pipelines.figures --table SWEEP/runs.parquet --metric success \
        --by planner.n_directions                    # writes SWEEP/figures/success_by_...png

| file | paper | what it shows |
|---|---|---|
| `fig2_start.png` | Fig. 2 | the vehicles at their starts, coloured by group, and their goals |
| `fig3_obstacles.png` | Fig. 3 | the obstacle function M_p (log colour scale), centres, cores |
| `fig4_goal_<g>.png` | Figs. 4/5 | the goal function w2 g of goal g, one file per goal |
| `fig6_online.png` | Fig. 6 | the online tracing: paths and vehicles at four poses k |
| `fig7_goal_vectors.png` | Fig. 7 | the goal vectors w2 g(X_s(theta_m)), one line per iteration |
| `fig8_composite.png` | Fig. 8 | the composite cost vectors per iteration, choices marked |
| `fig9_paths.png` | Fig. 9 | the final paths over the obstacle map, starts, ends, goals |
| `world_tracks.png` | - | moving obstacles: the paths with every obstacle's track |
| `world_discovery.png` | - | sensing: where and when each obstacle was first sensed |
| `altitude.png` | - | 3-D: every vehicle's altitude z against k and t, goal altitudes |

Figs. 4, 7 and 8 show a contour planner's goal function and cost vectors: for a planner without
a contour (troop.world `decision`, e.g. `planner=khatib`) they are skipped, and the command's
line says so. Figs. 7 and 8 show the first four cost vehicles, one panel each, with the pose k
at which each arrived (first within its goal tolerance) marked on the iteration axis: Fig. 8's
x axis, Fig. 7's iteration colour bar (and the vector it holds from then on, dashed). A colour
scale that is not linear or is clipped says so on its colour bar ("M$_p$ (cost, log scale,
clipped below ...)").
Maps are in workspace coordinates, y up, equal aspect. The goal function is recomputed from the
metadata (`goal_cost`, `w_goal`, the goal point) on the obstacle map's grid.

A 3-D run (troop.world `dimensions` 3) draws the same files: the maps of the troop (Figs. 2, 6, 9,
`world_tracks`) are top views, x-y projections titled so, obstacles and goals the circles of
their radius at their x-y with their heights beside them; Figs. 3 and 4 are the horizontal
slice of the logged map (at `obstacle_map_height`); Figs. 7 and 8 put the contour's directions
(a Fibonacci lattice on the sphere: no angle orders them) at their index m. `altitude.png`
shows what a top view cannot: the altitudes against time.

The sweep figure plots a metric of an aggregate table (one row per run; only rows with status
`complete` count) against a swept parameter: a boolean metric as a rate with its 95% Wilson
interval, a numeric one as a mean with its 95% t interval; runs whose swept value is null
(`sensing.range=null`) are a value of their own, drawn last.

Drawn with matplotlib's object API (`Figure`, no pyplot): no display, no global state. Every file
is written through a temporary file and `os.replace`. The figures themselves are in
`pipelines.paper_figures`, `pipelines.cost_figures`, `pipelines.world_figures`,
`pipelines.aerial_figures` and `pipelines.sweep_figure`, their shared drawing in
`pipelines.drawing` and `pipelines.colour_scales`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipelines.aerial_figures import aerial_figure_makers
from pipelines.drawing import save
from pipelines.paper_figures import figure_makers, skipped_figures
from pipelines.read import LogError, each_run, read_run
from pipelines.sweep_figure import TableError, table_figure
from pipelines.world_figures import world_figure_makers


def run_figures(path: str | Path) -> tuple[list[Path], str | None]:
    """Write the figures of the run at `path` (run folder or run.mcap) into its `figures/`
    -> the files written, and the line naming those its planner has not (None: all)."""
    log = read_run(path)
    folder = log.path.parent / "figures"
    try:
        makers = [*figure_makers(log), *world_figure_makers(log), *aerial_figure_makers(log)]
        written = []
        for name, make in makers:
            save(make(), folder / f"{name}.png")
            written.append(folder / f"{name}.png")
    except KeyError as error:
        raise LogError(f"{log.path}: troop.world metadata lacks {error}") from error
    return written, skipped_figures(log)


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
        written, skipped = run_figures(path)
        line = f"{written[0].parent}: {len(written)} figures"
        return line if skipped is None else f"{line}; {skipped}"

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
