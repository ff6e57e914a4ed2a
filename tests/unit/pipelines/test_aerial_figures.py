"""The figures of a 3-D run (scenario=aerial, recorded in-process to run.mcap), checked artist by
artist against the run: the troop's maps are top views (x-y projections, titled so, obstacles
and goals as circles at their x-y with their heights written beside them, no slice of the map
under them), Figs. 3 and 4 name their slice, Figs. 7 and 8 put the contour at its direction
index, and `altitude.png` draws every vehicle's z against k with its goal's altitude."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from support.figures import expected_names
from support.runs import Run, composed, record

from pipelines.aerial_figures import aerial_figure_makers, altitude
from pipelines.cost_figures import fig7_goal_vectors, fig8_composite
from pipelines.drawing import ITERATION
from pipelines.figures import run_figures
from pipelines.paper_figures import fig2_start, fig3_obstacles, fig6_online, fig9_paths, goal_field
from pipelines.read import RunLog, read_run
from troop.core.world import map_grid
from troop.log_contract import group_colour

AERIAL = ("scenario=aerial", "seed=1")
TOP_VIEW = "top view (x-y projection; heights z beside obstacles and goals)"


@pytest.fixture(scope="module")
def aerial(tmp_path_factory: pytest.TempPathFactory) -> tuple[Run, RunLog]:
    folder = tmp_path_factory.mktemp("aerial") / "run"
    config, resolved = composed(*AERIAL)
    run = record(config, resolved, folder, mcap=True)
    return run, read_run(folder)


def rgba(group: int) -> tuple[float, ...]:
    return (*(channel / 255 for channel in group_colour(group)), 1.0)


def xy(line: Line2D) -> np.ndarray:
    return np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)


def group_lines(ax: Axes) -> list[Line2D]:
    return [line for line in ax.lines if str(line.get_label()).startswith("group ")]


def groups(run: Run) -> list[tuple[int, np.ndarray]]:
    group = run.scenario.vehicle_group
    return [(int(g), np.flatnonzero(group == g)) for g in np.unique(group)]


def paths(points: np.ndarray) -> np.ndarray:
    """(K+1, p, 2) -> the p paths one after another, NaN rows between them (drawing.polylines)."""
    gaps = np.full((points.shape[1], 1, 2), np.nan)
    return np.concatenate([np.swapaxes(points, 0, 1), gaps], axis=1).reshape(-1, 2)


def check_top_view(ax: Axes, run: Run) -> None:
    """Workspace x-y, equal aspect, no backdrop; each obstacle's core a dashed circle at its x-y
    and its height beside it; each goal's tolerance circle at its x-y with its height."""
    scenario = run.scenario
    workspace, obstacles = scenario.world.workspace, scenario.world.obstacles
    assert ax.get_xlim() == pytest.approx((workspace.lower[0], workspace.upper[0]))
    assert ax.get_ylim() == pytest.approx((workspace.lower[1], workspace.upper[1]))
    assert ax.get_aspect() == 1.0 and len(ax.images) == 0
    cores = [p for p in ax.patches if isinstance(p, Circle) and p.get_linestyle() == "--"]
    assert len(cores) == len(obstacles)
    for circle, centre, width in zip(cores, obstacles.centres, obstacles.widths, strict=True):
        assert circle.center == pytest.approx(tuple(centre[:2]))
        assert circle.radius == pytest.approx(scenario.core_radius * width)
    rings = [p for p in ax.patches if isinstance(p, Circle) and p.get_linestyle() == "solid"]
    assert [ring.center for ring in rings] == [tuple(goal[:2]) for goal in scenario.goals]
    heights = [text.get_text() for text in ax.texts if text.get_text().startswith("z ")]
    points = np.concatenate([obstacles.centres, scenario.goals])
    assert sorted(heights) == sorted(f"z {z:.1f}" for z in points[:, 2])


# --- the maps of the troop: top views -------------------------------------------------------------


def test_fig9_is_a_top_view_of_the_paths(aerial: tuple[Run, RunLog]) -> None:
    run, log = aerial
    fig = fig9_paths(log)
    ax, *_ = fig.axes
    assert ax.get_title() == f"Fig. 9: final paths of 4 vehicles over {log.steps} steps\n{TOP_VIEW}"
    check_top_view(ax, run)
    positions = run.kept.positions  # (K+1, m, 3) as the loop handed them out
    lines = group_lines(ax)
    assert [line.get_label() for line in lines][:2] == ["group 0 (2)", "group 1 (2)"]
    for line, (g, members) in zip(lines, groups(run), strict=False):
        np.testing.assert_array_equal(xy(line), paths(positions[:, members, :2]))
        assert to_rgba(line.get_color()) == pytest.approx(rgba(g))
    assert not ax.collections  # no iso-lines of a slice either


def test_fig2_and_fig6_are_top_views(aerial: tuple[Run, RunLog]) -> None:
    run, log = aerial
    ax, *_ = fig2_start(log).axes
    assert ax.get_title() == f"Fig. 2: 4 vehicles at their starting points\n{TOP_VIEW}"
    check_top_view(ax, run)
    starts = [text for text in ax.texts if not text.get_text().startswith("z ")]
    assert [text.get_text() for text in starts] == [
        f"{i}: z {z:.1f}" for i, z in enumerate(run.scenario.starts[:, 2])
    ]
    for text, start in zip(starts, run.scenario.starts, strict=True):
        assert text.xy == pytest.approx(tuple(start[:2]))
    fig = fig6_online(log)
    assert fig.get_suptitle() == f"Fig. 6: online tracing of the paths of 4 vehicles\n{TOP_VIEW}"
    for panel in fig.axes:
        check_top_view(panel, run)


# --- the fields: the map's slice ----------------------------------------------------------------


def test_fig3_is_the_slice_of_the_map(aerial: tuple[Run, RunLog]) -> None:
    run, log = aerial
    height = run.header.obstacle_map.height
    assert height is not None and log.world["obstacle_map_height"] == height
    ax, _ = fig3_obstacles(log).axes
    assert ax.get_title().endswith(f"\nhorizontal slice at z = {height:g}")
    (image,) = ax.images
    np.testing.assert_array_equal(image.get_array(), run.header.obstacle_map.values)


def test_the_goal_function_is_the_3d_distance_over_the_slice(aerial: tuple[Run, RunLog]) -> None:
    run, log = aerial
    points, _ = map_grid(run.scenario.world.workspace, log.obstacle_map.shape[0])  # z = height
    for g, goal in enumerate(run.scenario.goals):
        expected = log.world["w_goal"] * np.linalg.norm(points - goal, axis=-1)
        np.testing.assert_allclose(goal_field(log, g), expected, rtol=1e-12)


# --- the cost vectors at their direction index --------------------------------------------


def test_figs7_and_8_index_the_directions(aerial: tuple[Run, RunLog]) -> None:
    _, log = aerial
    n = len(log.world["contour_directions"])
    note = f"directions m of N = {n}: a Fibonacci lattice on the sphere"
    fig7 = fig7_goal_vectors(log)
    assert fig7.get_suptitle().endswith(f"\n{note}")
    panels = [ax for ax in fig7.axes if ax.get_ylabel() == "w$_2$ g (cost)"]
    assert panels[-1].get_xlabel() == "contour point X$_s$ at direction index m"
    for ax in panels:
        assert ax.get_xlim() == (0, n - 1)
        assert all(float(t).is_integer() for t in ax.get_xticks())
    fig8 = fig8_composite(log)
    assert fig8.get_suptitle().endswith(f"\n{note}")
    *images, _ = fig8.axes
    for j, ax in enumerate(images):
        assert ax.get_ylabel() == "direction index m"
        assert ax.get_ylim() == (-0.5, n - 0.5)
        (chosen,) = [line for line in ax.lines if line.get_label() == "chosen"]
        np.testing.assert_array_equal(chosen.get_ydata(), log.chosen[:, j])


# --- the altitudes --------------------------------------------------------------------------------


def test_altitude_against_time(aerial: tuple[Run, RunLog]) -> None:
    run, log = aerial
    fig = altitude(log)
    ax = fig.axes[0]
    K = log.steps
    assert ax.get_title() == f"Altitude of 4 vehicles against time, k = 0..{K}"
    assert (ax.get_xlabel(), ax.get_ylabel()) == (ITERATION, "altitude z (distance units)")
    workspace = run.scenario.world.workspace
    assert ax.get_ylim() == pytest.approx((workspace.lower[2], workspace.upper[2]))
    assert ax.get_xlim() == (0, K)
    (time,) = ax.child_axes
    assert time.get_xlabel() == f"time t = k dt (s; dt = {run.scenario.dt:g} s)"
    positions = run.kept.positions
    k = np.arange(K + 1, dtype=float)
    flags = run.kept.arrived  # (K+1, m) the loop's arrival flags
    arrived_at = np.where(flags.any(axis=0), flags.argmax(axis=0), -1)
    dashed = [line for line in ax.lines if line.get_linestyle() == "--" and len(line.get_xdata())]
    for (g, members), line in zip(groups(run), group_lines(ax), strict=True):
        tracks = np.stack(np.broadcast_arrays(k[:, None], positions[:, members, 2]), axis=-1)
        np.testing.assert_array_equal(xy(line), paths(tracks))
        assert to_rgba(line.get_color()) == pytest.approx(rgba(g))
        goal = [d for d in dashed if to_rgba(d.get_color()) == pytest.approx(rgba(g))]
        assert [d.get_ydata()[0] for d in goal] == list(np.unique(run.scenario.targets[members, 2]))
        (dots,) = [
            d
            for d in ax.lines
            if d.get_marker() == "o" and to_rgba(d.get_color()) == pytest.approx(rgba(g))
        ]
        done = members[arrived_at[members] >= 0]
        np.testing.assert_array_equal(dots.get_xdata(), arrived_at[done])
        np.testing.assert_array_equal(dots.get_ydata(), positions[arrived_at[done], done, 2])
    (legend,) = fig.legends
    texts = [text.get_text() for text in legend.get_texts()]
    assert texts == [
        "group 0 (2)",
        "group 1 (2)",
        "goal altitude",
        "goal tolerance",
        "arrival",
    ]


def test_the_figures_of_a_3d_run(aerial: tuple[Run, RunLog]) -> None:
    """Every file of a 2-D run, and the altitudes; a 2-D log has no aerial figure."""
    run, log = aerial
    assert run.folder is not None
    written, skipped = run_figures(run.folder)
    assert skipped is None
    names = {path.name for path in written}
    assert names == expected_names(len(run.scenario.goals)) | {"altitude.png"}
    flat = replace(log, world={**log.world, "dimensions": 2})
    assert aerial_figure_makers(flat) == []
    assert isinstance(aerial_figure_makers(log)[0][1](), Figure)
