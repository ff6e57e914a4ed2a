"""pipelines.paper_figures and pipelines.cost_figures: the figures of section 5 of Sanyal et al.
(2012) drawn from real logs of in-process runs, checked artist by artist against the run itself
(the costs and arrival flags the loop handed out, the scenario it ran): axes, labels, titles,
colour scales, images, lines, patches and legends. (The PNGs written by `python -m
pipelines.figures` are end-to-end tests.)"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import LogNorm, PowerNorm, to_rgba
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from support.runs import Run, composed, record

from pipelines.cost_figures import fig7_goal_vectors, fig8_composite
from pipelines.paper_figures import (
    fig2_start,
    fig3_obstacles,
    fig4_goal,
    fig6_online,
    fig9_paths,
    figure_makers,
    snapshot_poses,
)
from pipelines.read import RunLog, read_run
from troop.config.schema import ContourPlannerConfig, GoalCost
from troop.core.world import map_grid
from troop.log_contract import group_colour

RUNS = {
    "two_groups": ("scenario=two_groups", "seed=1", "scenario.max_steps=40"),
    "passino": ("scenario=passino", "scenario.max_steps=60"),
    "swarm": (  # more than 12 cost vehicles, own targets that are not the goal points
        "scenario=swarm",
        "scenario.layout.n_vehicles=20",
        "scenario.obstacles.count=3",
        "scenario.max_steps=6",
        "record.costs.vehicles=all",
    ),
    "costless": ("scenario=passino", "scenario.max_steps=10", "record.costs.first=0"),
    "arriving": ("scenario=two_groups", "seed=3", "scenario.max_steps=150"),  # 1 and 3 arrive
}
XY = ("x$_1$ (distance units)", "x$_2$ (distance units)")
ITERATION = "iteration k (steps)"


class Logged:
    """A run recorded in-process to run.mcap, and its log as the pipelines read it."""

    def __init__(self, run: Run) -> None:
        assert run.folder is not None
        self.run = run
        self.log: RunLog = read_run(run.folder)
        self.groups = [
            (g, np.flatnonzero(run.scenario.vehicle_group == g))
            for g in np.unique(run.scenario.vehicle_group)
        ]


@pytest.fixture(scope="module")
def logged(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Logged]:
    root = tmp_path_factory.mktemp("figures")
    made = {}
    for name, overrides in RUNS.items():
        config, resolved = composed(*overrides)
        made[name] = Logged(record(config, resolved, root / name, mcap=True))
    return made


# --- helpers -------------------------------------------------------------------------------


def rgba(group: int) -> tuple[float, ...]:
    return (*(channel / 255 for channel in group_colour(group)), 1.0)


def legend_texts(fig: Figure) -> list[str]:
    (legend,) = fig.legends
    return [text.get_text() for text in legend.get_texts()]


def labelled(ax: Axes, prefix: str) -> list[Line2D]:
    return [line for line in ax.lines if str(line.get_label()).startswith(prefix)]


def unlabelled(ax: Axes) -> list[Line2D]:
    return [line for line in ax.lines if str(line.get_label()).startswith("_")]


def xy(line: Line2D) -> np.ndarray:
    return np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)


def check_map_axes(fig: Figure, logged: Logged, title: str, colorbar: str) -> Axes:
    """The map and its colour bar: two axes, the map in workspace coordinates, y up."""
    assert len(fig.axes) == 2
    ax, bar = fig.axes
    assert ax.get_title() == title
    assert (ax.get_xlabel(), ax.get_ylabel()) == XY
    assert bar.get_ylabel() == colorbar
    workspace = logged.run.scenario.world.workspace
    assert ax.get_xlim() == pytest.approx((workspace.lower[0], workspace.upper[0]))
    assert ax.get_ylim() == pytest.approx((workspace.lower[1], workspace.upper[1]))
    assert ax.get_aspect() == 1.0
    (image,) = ax.images
    assert image.origin == "lower"
    x0, x1, y0, y1 = image.get_extent()
    assert (x0, y0, x1, y1) == pytest.approx([*workspace.lower, *workspace.upper])
    return ax


def check_obstacles(ax: Axes, logged: Logged) -> None:
    """A dashed core circle per obstacle, the centres as one line of '+' markers."""
    obstacles, core = logged.run.scenario.world.obstacles, logged.run.scenario.core_radius
    cores = [p for p in ax.patches if isinstance(p, Circle) and p.get_linestyle() == "--"]
    assert len(cores) == len(obstacles) > 0
    for circle, centre, width in zip(cores, obstacles.centres, obstacles.widths, strict=True):
        assert circle.center == pytest.approx(tuple(centre))
        assert circle.radius == pytest.approx(core * width)
    (centres,) = labelled(ax, "obstacle centre")
    assert centres.get_marker() == "+"
    np.testing.assert_allclose(xy(centres), obstacles.centres)


def check_goals(ax: Axes, logged: Logged) -> None:
    """A star per goal in its group's colour; a tolerance circle around it when there is one."""
    scenario = logged.run.scenario
    stars = [line for line in unlabelled(ax) if line.get_marker() == "*"]
    assert len(stars) == len(scenario.goals)
    for g, (star, goal) in enumerate(zip(stars, scenario.goals, strict=True)):
        np.testing.assert_allclose(xy(star), [goal])
        assert to_rgba(star.get_color()) == pytest.approx(rgba(g))
    rings = [p for p in ax.patches if isinstance(p, Circle) and p.get_linestyle() == "solid"]
    if scenario.goal_tolerance is None:
        assert rings == []
    else:
        assert [ring.radius for ring in rings] == [scenario.goal_tolerance] * len(scenario.goals)
        assert [ring.center for ring in rings] == [tuple(goal) for goal in scenario.goals]


def arrival_poses(logged: Logged) -> np.ndarray:
    """(m,) the first pose at which the loop flagged each vehicle arrived, -1 if never."""
    flags = logged.run.kept.arrived  # (K+1, m)
    return np.where(flags.any(axis=0), flags.argmax(axis=0), -1)


def arrival_lines(ax: Axes) -> list[Line2D]:
    return [line for line in ax.lines if line.get_label() == "arrival"]


def loop_costs(logged: Logged, term: str, vehicle: int) -> np.ndarray:
    """(K, N) the term's vector of `vehicle` at every step, as the loop handed it out."""
    return np.array([getattr(c, term)[vehicle] for c in logged.run.kept.costs], np.float32)


def chosen_costs(logged: Logged, term: str) -> np.ndarray:
    """(K, c) the term at the chosen direction, from the costs the loop handed out."""
    vehicles = logged.log.cost_vehicles
    return np.array(
        [getattr(c, term)[vehicles, c.chosen[vehicles]] for c in logged.run.kept.costs],
        dtype=np.float32,
    )


# --- Fig. 2 ---------------------------------------------------------------------------------


def test_fig2_the_troop_at_its_starts(logged: dict[str, Logged]) -> None:
    two = logged["two_groups"]
    fig = fig2_start(two.log)
    ax = check_map_axes(fig, two, "Fig. 2: 4 vehicles at their starting points", "M$_p$ (cost)")
    np.testing.assert_array_equal(ax.images[0].get_array(), two.log.obstacle_map)
    assert ax.images[0].get_cmap().name == "Greys"
    vehicles = labelled(ax, "group ")
    assert [v.get_label() for v in vehicles] == ["group 0 (2)", "group 1 (2)"]
    for line, (g, members) in zip(vehicles, two.groups, strict=True):
        np.testing.assert_allclose(xy(line), two.run.scenario.starts[members])
        assert to_rgba(line.get_color()) == pytest.approx(rgba(g))
    assert [text.get_text() for text in ax.texts] == ["0", "1", "2", "3"]  # labelled vehicles
    for text, start in zip(ax.texts, two.run.scenario.starts, strict=True):
        assert text.xy == pytest.approx(tuple(start))
    check_goals(ax, two)
    check_obstacles(ax, two)
    assert len(ax.patches) == 8 + 2  # 8 cores, 2 goal tolerance circles
    assert legend_texts(fig) == [
        "group 0 (2)",
        "group 1 (2)",
        "goal",
        "core (1 v$_i$)",
        "obstacle centre",
    ]


def test_fig2_of_one_vehicle_and_of_a_swarm(logged: dict[str, Logged]) -> None:
    passino = logged["passino"]
    fig = fig2_start(passino.log)
    ax = check_map_axes(fig, passino, "Fig. 2: the vehicle at its starting point", "M$_p$ (cost)")
    check_goals(ax, passino)  # no tolerance circle: Passino never stops
    assert len(ax.patches) == 6
    assert legend_texts(fig) == ["group 0 (1)", "goal", "core (1 v$_i$)", "obstacle centre"]

    swarm = logged["swarm"]
    fig = fig2_start(swarm.log)
    ax = check_map_axes(fig, swarm, "Fig. 2: 20 vehicles at their starting points", "M$_p$ (cost)")
    assert len(ax.texts) == 0  # more than 10 vehicles: no labels
    own = [line for line in unlabelled(ax) if line.get_marker() == "."]
    assert len(own) == 4  # each group's own targets, in its colour
    for line, (g, members) in zip(own, swarm.groups, strict=True):
        np.testing.assert_allclose(xy(line), swarm.run.scenario.targets[members])
        assert to_rgba(line.get_color()) == pytest.approx(rgba(g))
    assert legend_texts(fig) == [
        *(f"group {g} (5)" for g in range(4)),
        "own target",
        "goal",
        "core (1 v$_i$)",
        "obstacle centre",
    ]


# --- Fig. 3 ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "combine"), [("two_groups", "sum of peaks, eq. 12"), ("passino", "max of peaks")]
)
def test_fig3_the_obstacle_function(logged: dict[str, Logged], name: str, combine: str) -> None:
    run = logged[name]
    fig = fig3_obstacles(run.log)
    title = f"Fig. 3: obstacle function M$_p$ ({combine})"
    values = run.run.header.obstacle_map.values
    floor = 1e-4 * values.max()
    colorbar = f"M$_p$ (cost, log scale, clipped below {floor:.2g})"
    ax = check_map_axes(fig, run, title, colorbar)
    (image,) = ax.images
    np.testing.assert_array_equal(image.get_array(), values)
    assert image.get_cmap().name == "viridis"
    # the colours are logarithmic from the floor to the highest peak, and the bar says so
    norm = image.norm
    assert isinstance(norm, LogNorm) and norm.clip
    assert (norm.vmin, norm.vmax) == pytest.approx((floor, values.max()))
    bar = fig.axes[1]
    assert bar.get_yscale() == "log"
    assert image.colorbar is not None and image.colorbar.extend == "min"
    check_obstacles(ax, run)
    assert len(ax.lines) == 1 and len(ax.patches) == len(run.run.scenario.world.obstacles)
    assert legend_texts(fig) == ["core (1 v$_i$)", "obstacle centre"]


# --- Figs. 4/5 ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "goal", "title", "weight"),
    [
        ("two_groups", 0, "goal 0 at (-10, 10), distance", "1"),
        ("two_groups", 1, "goal 1 at (10, 10), distance", "1"),
        ("passino", 0, "goal 0 at (25, 25), squared distance", "0.0001"),
    ],
)
def test_fig4_the_goal_function(
    logged: dict[str, Logged], name: str, goal: int, title: str, weight: str
) -> None:
    run = logged[name]
    fig = fig4_goal(run.log, goal)
    colorbar = f"w$_2$ g (cost; w$_2$ = {weight})"
    ax = check_map_axes(fig, run, f"Figs. 4/5: goal function of {title}", colorbar)
    # w2 g on the map's cell centres, recomputed here from the run's own planner and scenario
    planner = run.run.config.planner
    assert isinstance(planner, ContourPlannerConfig)
    cells = run.run.config.record.map_cells
    points, _ = map_grid(run.run.scenario.world.workspace, cells)
    distance = np.linalg.norm(points - run.run.scenario.goals[goal], axis=-1)
    squared = planner.goal_cost is GoalCost.squared
    expected = planner.w_goal * (distance**2 if squared else distance)
    (image,) = ax.images
    assert image.get_array().shape == (cells, cells)
    np.testing.assert_allclose(image.get_array(), expected, rtol=1e-9)
    assert image.get_cmap().name == "cividis"
    (contours,) = ax.collections
    assert isinstance(contours, ContourSet) and len(contours.levels) > 2
    (star,) = ax.lines
    assert star.get_label() == f"goal {goal}" and star.get_marker() == "*"
    np.testing.assert_allclose(xy(star), [run.run.scenario.goals[goal]])
    assert legend_texts(fig) == [f"goal {goal}"]


# --- Fig. 6 ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("steps", "poses"),
    [(220, [55, 110, 165, 220]), (6, [2, 3, 5, 6]), (2, [1, 2]), (0, [0])],
)
def test_fig6_shows_evenly_spaced_poses_ending_at_the_last(steps: int, poses: list[int]) -> None:
    assert snapshot_poses(steps, 4).tolist() == poses


@pytest.mark.parametrize(
    ("name", "poses", "titles"),
    [
        (  # vehicle 3 arrives at 115, vehicle 1 at 148; 0 and 2 not within 150 steps
            "arriving",
            [38, 75, 113, 150],
            [f"k = {k}: {n} of 4 arrived" for k, n in ((38, 0), (75, 0), (113, 0), (150, 2))],
        ),
        ("passino", [15, 30, 45, 60], ["k = 15", "k = 30", "k = 45", "k = 60"]),  # not judged
        ("swarm", [2, 3, 5, 6], [f"k = {k}: 0 of 20 arrived" for k in (2, 3, 5, 6)]),
    ],
)
def test_fig6_the_paths_as_traced_up_to_each_shown_pose(
    logged: dict[str, Logged], name: str, poses: list[int], titles: list[str]
) -> None:
    run = logged[name]
    fig = fig6_online(run.log)
    m = run.run.scenario.n_vehicles
    assert fig.get_suptitle() == (
        f"Fig. 6: online tracing of the paths of {m} vehicle{'s' * (m != 1)}"
    )
    assert len(fig.axes) == 4  # no colour bar: the tracing has no backdrop
    assert [ax.get_title() for ax in fig.axes] == titles
    positions = run.run.kept.positions  # (K+1, m, 2) what the loop handed out
    workspace = run.run.scenario.world.workspace
    for ax, k in zip(fig.axes, poses, strict=True):
        assert len(ax.images) == 0
        assert ax.get_xlim() == pytest.approx((workspace.lower[0], workspace.upper[0]))
        assert ax.get_aspect() == 1.0
        paths = labelled(ax, "group ")
        assert len(paths) == len(run.groups)
        for line, (g, members) in zip(paths, run.groups, strict=True):
            assert to_rgba(line.get_color())[:3] == pytest.approx(rgba(g)[:3])
            points = xy(line).reshape(len(members), k + 2, 2)  # poses 0..k, then a NaN row
            np.testing.assert_allclose(
                points[:, :-1], np.swapaxes(positions[: k + 1, members], 0, 1)
            )
        marks = [line for line in unlabelled(ax) if line.get_marker() == "o"]
        for mark, (_, members) in zip(marks, run.groups, strict=True):
            np.testing.assert_allclose(xy(mark), positions[k, members])
        check_goals(ax, run)
        check_obstacles(ax, run)
    assert [ax.get_xlabel() for ax in fig.axes] == ["", "", XY[0], XY[0]]  # outer labels only
    assert [ax.get_ylabel() for ax in fig.axes] == [XY[1], "", XY[1], ""]
    assert legend_texts(fig)[-1] == "vehicle at k"


def test_fig6_of_a_single_step_is_one_panel(logged: dict[str, Logged]) -> None:
    swarm = logged["swarm"]
    short = replace(swarm.log, positions=swarm.log.positions[:2], headings=swarm.log.headings[:2])
    fig = fig6_online(short)
    (ax,) = fig.axes
    assert ax.get_title() == "k = 1: 0 of 20 arrived"


# --- Fig. 9 ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "title", "entries"),
    [
        ("two_groups", "4 vehicles over 40 steps", ["group 0 (2)", "group 1 (2)"]),
        ("passino", "1 vehicle over 60 steps", ["group 0 (1)"]),
        ("swarm", "20 vehicles over 6 steps", [f"group {g} (5)" for g in range(4)]),
    ],
)
def test_fig9_one_path_line_per_group_over_the_obstacle_map(
    logged: dict[str, Logged], name: str, title: str, entries: list[str]
) -> None:
    run = logged[name]
    fig = fig9_paths(run.log)
    ax = check_map_axes(fig, run, f"Fig. 9: final paths of {title}", "M$_p$ (cost)")
    assert ax.images[0].get_cmap().name == "Greys"
    (contours,) = ax.collections  # the obstacle map's iso-lines
    assert isinstance(contours, ContourSet) and len(contours.levels) > 2
    paths = labelled(ax, "group ")
    assert [p.get_label() for p in paths] == entries  # one line per group
    positions = run.run.kept.positions
    for line, (g, members) in zip(paths, run.groups, strict=True):
        assert to_rgba(line.get_color())[:3] == pytest.approx(rgba(g)[:3])
        points = xy(line).reshape(len(members), len(positions) + 1, 2)  # NaN row between paths
        assert np.all(np.isnan(points[:, -1]))
        np.testing.assert_allclose(points[:, :-1], np.swapaxes(positions[:, members], 0, 1))
    # the start and the end of every vehicle, one marker line per group for each
    marks = [line for line in unlabelled(ax) if line.get_marker() == "o"]
    assert len(marks) == 2 * len(run.groups)
    starts, ends = marks[: len(run.groups)], marks[len(run.groups) :]
    for start, end, (_, members) in zip(starts, ends, run.groups, strict=True):
        np.testing.assert_allclose(xy(start), positions[0, members])
        np.testing.assert_allclose(xy(end), positions[-1, members])
    check_goals(ax, run)
    check_obstacles(ax, run)
    own = ["own target"] if name == "swarm" else []
    expected = [*entries, "start", "end", *own, "goal", "core (1 v$_i$)", "obstacle centre"]
    assert legend_texts(fig) == expected


# --- Fig. 7 ---------------------------------------------------------------------------------


def panel_axes(fig: Figure) -> tuple[list[Axes], list[Axes]]:
    """The panels and the colour bars of a figure of vehicle panels."""
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    return panels, bars


@pytest.mark.parametrize(
    ("name", "titles"),
    [
        (
            "arriving",
            [
                "vehicle 0 (group 0), not arrived",
                "vehicle 1 (group 0), arrived at k = 148",
                "vehicle 2 (group 1), not arrived",
                "vehicle 3 (group 1), arrived at k = 115",
            ],
        ),
        ("passino", ["vehicle 0 (group 0), no goal tolerance: arrival not judged"]),
    ],
)
def test_fig7_every_iterations_logged_goal_vector_coloured_by_iteration(
    logged: dict[str, Logged], name: str, titles: list[str]
) -> None:
    run = logged[name]
    fig = fig7_goal_vectors(run.log)
    assert fig.get_suptitle() == (
        "Fig. 7: goal vectors w$_2$ g over the contour, one line per iteration"
    )
    panels, bars = panel_axes(fig)
    assert [ax.get_title(loc="left") for ax in panels] == titles
    K = run.run.tally.steps
    degrees = np.degrees(run.run.header.contour.headings)
    arrived_at = arrival_poses(run)
    for j, (ax, bar) in enumerate(zip(panels, bars, strict=True)):
        vehicle = int(run.log.cost_vehicles[j])
        assert vehicle == j and ax.get_ylabel() == "w$_2$ g (cost)"
        (lines,) = ax.collections
        assert isinstance(lines, LineCollection)
        goal = loop_costs(run, "goal", vehicle)  # (K, N)
        segments = np.array(lines.get_segments())  # (K, N, 2): (theta_m, w2 g) per iteration
        assert segments.shape == (K, len(degrees), 2)
        np.testing.assert_allclose(segments[..., 0], np.broadcast_to(degrees, (K, len(degrees))))
        np.testing.assert_array_equal(segments[..., 1], goal)
        np.testing.assert_array_equal(lines.get_array(), np.arange(K))  # coloured by k
        assert (lines.norm.vmin, lines.norm.vmax) == (0, K)
        assert bar.get_ylabel() == ITERATION
        # the arrival: a line at its pose on the colour bar, its vector then drawn dashed
        k = int(arrived_at[vehicle])
        marks, curves = arrival_lines(bar), arrival_lines(ax)
        if k < 0:
            assert marks == curves == []
            continue
        ((mark,),) = [marks]
        assert mark.get_ydata() == pytest.approx([k, k])
        (curve,) = curves
        np.testing.assert_allclose(curve.get_xdata(), degrees)
        np.testing.assert_array_equal(curve.get_ydata(), goal[k])
        assert curve.get_linestyle() == "--"
    assert panels[-1].get_xlabel() == "contour point X$_s$ at θ$_m$ (degrees)"


def test_fig7_draws_the_first_four_cost_vehicles(logged: dict[str, Logged]) -> None:
    swarm = logged["swarm"]
    panels, bars = panel_axes(fig7_goal_vectors(swarm.log))
    assert len(swarm.log.cost_vehicles) == 20 and len(panels) == len(bars) == 4
    for j, ax in enumerate(panels):
        (lines,) = ax.collections
        segments = np.array(lines.get_segments())
        np.testing.assert_array_equal(segments[..., 1], loop_costs(swarm, "goal", j))


# --- Fig. 8 ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "panels"), [("arriving", 4), ("two_groups", 4), ("passino", 1), ("swarm", 4)]
)
def test_fig8_one_image_per_panel(logged: dict[str, Logged], name: str, panels: int) -> None:
    run = logged[name]
    fig = fig8_composite(run.log)
    assert fig.get_suptitle() == (
        "Fig. 8: composite cost vectors per iteration (above each step's minimum)"
    )
    *axes, bar = fig.axes
    assert len(axes) == panels  # the first four cost vehicles at most
    K, n = run.run.tally.steps, len(run.run.header.contour.headings)
    degrees = np.degrees(run.run.header.contour.headings)
    group = run.run.scenario.vehicle_group
    arrived_at = arrival_poses(run)
    shown = []
    for j, ax in enumerate(axes):
        vehicle = int(run.log.cost_vehicles[j])
        assert ax.get_title(loc="left").startswith(f"vehicle {vehicle} (group {group[vehicle]}), ")
        assert ax.get_ylabel() == "θ$_m$ (degrees)"
        (image,) = ax.images
        composite = loop_costs(run, "composite", vehicle)
        relative = composite - composite.min(axis=1, keepdims=True)  # (K, N)
        shown.append(relative)
        assert image.get_array().shape == (n, K)
        np.testing.assert_allclose(image.get_array(), relative.T, rtol=1e-6)
        chosen = [line for line in ax.lines if line.get_label() == "chosen"]
        (chosen,) = chosen
        picks = [c.chosen[vehicle] for c in run.run.kept.costs]
        np.testing.assert_array_equal(chosen.get_xdata(), np.arange(K))
        np.testing.assert_allclose(chosen.get_ydata(), degrees[picks])
        x0, x1, _, _ = image.get_extent()
        assert (x0, x1) == (-0.5, K - 0.5)
        assert ax.get_xlim() == (-0.5, K + 0.5)  # to the final pose, where one may arrive
        # the arrival: a vertical line at the pose the loop flagged it arrived
        k = int(arrived_at[vehicle])
        marks = arrival_lines(ax)
        assert [mark.get_xdata() for mark in marks] == ([[k, k]] if k >= 0 else [])
    assert [ax.get_xlabel() for ax in axes] == [""] * (panels - 1) + [ITERATION]
    arrival = ["arrival"] if (arrived_at[run.log.cost_vehicles[:panels]] >= 0).any() else []
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["chosen", *arrival]
    # a square-root colour scale up to the 99.5th percentile, and the bar says so
    top = np.percentile(np.stack(shown, axis=1), 99.5)
    norm = axes[0].images[0].norm
    assert isinstance(norm, PowerNorm) and norm.gamma == 0.5
    assert (norm.vmin, norm.vmax) == pytest.approx((0.0, top))
    assert bar.get_ylabel() == (
        "composite minus step minimum (cost, power 0.5 scale, clipped above "
        f"{top:.2g}, the 99.5th percentile)"
    )


def test_fig8_marks_the_arrivals_of_the_run_at_their_poses(logged: dict[str, Logged]) -> None:
    """Checked against hand values: in this run vehicle 3 arrives at 115, vehicle 1 at 148."""
    arriving = logged["arriving"]
    axes = fig8_composite(arriving.log).axes[:4]
    marks = [[line.get_xdata()[0] for line in arrival_lines(ax)] for ax in axes]
    assert marks == [[], [148], [], [115]]


# --- without cost vectors -------------------------------------------------------------------


def test_figs7_and_8_say_so_when_no_cost_vectors_were_logged(logged: dict[str, Logged]) -> None:
    costless = logged["costless"]
    assert costless.log.cost_vehicles.tolist() == []
    for fig in (fig7_goal_vectors(costless.log), fig8_composite(costless.log)):
        texts = [t.get_text() for ax in fig.axes for t in ax.texts]
        assert texts == ["no cost vectors logged"]
        assert all(len(ax.lines) == len(ax.images) == len(ax.collections) == 0 for ax in fig.axes)


def test_the_makers_are_one_per_figure_and_one_fig4_per_goal(logged: dict[str, Logged]) -> None:
    names = [name for name, _ in figure_makers(logged["two_groups"].log)]
    assert names == [
        "fig2_start",
        "fig3_obstacles",
        "fig4_goal_0",
        "fig4_goal_1",
        "fig6_online",
        "fig9_paths",
        "fig7_goal_vectors",
        "fig8_composite",
    ]
    assert [name for name, _ in figure_makers(logged["passino"].log)][2:4] == [
        "fig4_goal_0",
        "fig6_online",
    ]


def test_the_log_holds_what_the_run_recorded(logged: dict[str, Logged]) -> None:
    """The figures read the log; the checks above compare with the run: the two must agree."""
    for run in logged.values():
        np.testing.assert_array_equal(run.log.positions, run.run.kept.positions)
        assert run.log.steps == run.run.tally.steps > 0
