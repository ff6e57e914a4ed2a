"""pipelines.paper_figures: the figures of section 5 of Sanyal et al. (2012) drawn from real
logs of in-process runs, checked artist by artist against the run itself (the costs the loop
handed out, the scenario it ran): axes, labels, titles, images, lines, patches and legends.
(The PNGs written by `python -m pipelines.figures` are end-to-end tests.)"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from support.runs import Run, composed, record

from pipelines.paper_figures import (
    fig2_start,
    fig3_obstacles,
    fig4_goal,
    fig6_paths,
    fig7_goal_term,
    fig8_composite,
    figure_makers,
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
    ax = check_map_axes(fig, run, title, "M$_p$ (cost)")
    (image,) = ax.images
    np.testing.assert_array_equal(image.get_array(), run.run.header.obstacle_map.values)
    assert image.get_cmap().name == "viridis"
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


# --- Figs. 6/9 ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "title", "entries"),
    [
        ("two_groups", "paths of 4 vehicles over 40 steps", ["group 0 (2)", "group 1 (2)"]),
        ("passino", "paths of 1 vehicle over 60 steps", ["group 0 (1)"]),
        ("swarm", "paths of 20 vehicles over 6 steps", [f"group {g} (5)" for g in range(4)]),
    ],
)
def test_fig6_one_path_line_per_group(
    logged: dict[str, Logged], name: str, title: str, entries: list[str]
) -> None:
    run = logged[name]
    fig = fig6_paths(run.log)
    ax = check_map_axes(fig, run, f"Figs. 6/9: {title}", "M$_p$ (cost)")
    paths = labelled(ax, "group ")
    assert [p.get_label() for p in paths] == entries  # one line per group
    positions = run.run.kept.positions  # (K+1, m, 2) what the loop handed out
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


@pytest.mark.parametrize("name", ["two_groups", "passino"])
def test_fig7_one_line_per_cost_vehicle(logged: dict[str, Logged], name: str) -> None:
    run = logged[name]
    fig = fig7_goal_term(run.log)
    (ax,) = fig.axes
    assert ax.get_title() == "Fig. 7: goal term of the chosen direction per iteration"
    assert ax.get_xlabel() == ITERATION
    assert ax.get_ylabel() == "w$_2$ g at the chosen point (cost)"
    vehicles = run.log.cost_vehicles
    assert vehicles.tolist() == list(range(run.run.scenario.n_vehicles))
    assert len(ax.lines) == len(vehicles)
    goal = chosen_costs(run, "goal")  # (K, c)
    K = run.run.tally.steps
    group = run.run.scenario.vehicle_group
    for j, (line, vehicle) in enumerate(zip(ax.lines, vehicles, strict=True)):
        assert line.get_label() == f"vehicle {vehicle} (group {group[vehicle]})"
        assert to_rgba(line.get_color()) == pytest.approx(rgba(group[vehicle]))
        np.testing.assert_array_equal(line.get_xdata(), np.arange(K))
        np.testing.assert_array_equal(line.get_ydata(), goal[:, j])
    # the vehicles of one group are told apart by their line styles
    for _, members in run.groups:
        styles = [ax.lines[i].get_linestyle() for i in members]
        assert len(set(styles)) == len(styles)
    assert ax.get_xlim() == pytest.approx((0, K - 1))
    assert ax.get_ylim()[0] == 0
    legend = ax.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == [line.get_label() for line in ax.lines]


def test_fig7_of_many_cost_vehicles_has_one_legend_entry_per_group(
    logged: dict[str, Logged],
) -> None:
    swarm = logged["swarm"]
    fig = fig7_goal_term(swarm.log)
    (ax,) = fig.axes
    assert len(swarm.log.cost_vehicles) == 20 and len(ax.lines) == 20
    goal = chosen_costs(swarm, "goal")
    for j, line in enumerate(ax.lines):
        np.testing.assert_array_equal(line.get_ydata(), goal[:, j])
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == ["group 0", "group 1", "group 2", "group 3"]


# --- Fig. 8 ---------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "panels"), [("two_groups", 4), ("passino", 1), ("swarm", 4)])
def test_fig8_one_image_per_panel(logged: dict[str, Logged], name: str, panels: int) -> None:
    run = logged[name]
    fig = fig8_composite(run.log)
    assert fig.get_suptitle() == (
        "Fig. 8: composite cost vectors per iteration (above each step's minimum)"
    )
    *axes, bar = fig.axes
    assert len(axes) == panels  # the first four cost vehicles at most
    assert bar.get_ylabel() == "composite minus step minimum (cost)"
    K, n = run.run.tally.steps, len(run.run.header.contour.angles)
    degrees = np.degrees(run.run.header.contour.angles)
    group = run.run.scenario.vehicle_group
    for j, ax in enumerate(axes):
        vehicle = int(run.log.cost_vehicles[j])
        assert ax.get_title(loc="left") == f"vehicle {vehicle} (group {group[vehicle]})"
        assert ax.get_ylabel() == "θ$_m$ (degrees)"
        (image,) = ax.images
        composite = np.array([c.composite[vehicle] for c in run.run.kept.costs], np.float32)
        relative = composite - composite.min(axis=1, keepdims=True)  # (K, N)
        assert image.get_array().shape == (n, K)
        np.testing.assert_allclose(image.get_array(), relative.T, rtol=1e-6)
        (chosen,) = ax.lines
        picks = [c.chosen[vehicle] for c in run.run.kept.costs]
        np.testing.assert_array_equal(chosen.get_xdata(), np.arange(K))
        np.testing.assert_allclose(chosen.get_ydata(), degrees[picks])
        x0, x1, _, _ = image.get_extent()
        assert (x0, x1) == (-0.5, K - 0.5)
    assert [ax.get_xlabel() for ax in axes] == [""] * (panels - 1) + [ITERATION]
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["chosen"]


# --- without cost vectors -------------------------------------------------------------------


def test_figs7_and_8_say_so_when_no_cost_vectors_were_logged(logged: dict[str, Logged]) -> None:
    costless = logged["costless"]
    assert costless.log.cost_vehicles.tolist() == []
    for fig in (fig7_goal_term(costless.log), fig8_composite(costless.log)):
        texts = [t.get_text() for ax in fig.axes for t in ax.texts]
        assert texts == ["no cost vectors logged"]
        assert all(len(ax.lines) == len(ax.images) == 0 for ax in fig.axes)


def test_the_makers_are_one_per_figure_and_one_fig4_per_goal(logged: dict[str, Logged]) -> None:
    names = [name for name, _ in figure_makers(logged["two_groups"].log)]
    assert names == [
        "fig2_start",
        "fig3_obstacles",
        "fig4_goal_0",
        "fig4_goal_1",
        "fig6_paths",
        "fig7_goal_term",
        "fig8_composite",
    ]
    assert [name for name, _ in figure_makers(logged["passino"].log)][2:4] == [
        "fig4_goal_0",
        "fig6_paths",
    ]


def test_the_log_holds_what_the_run_recorded(logged: dict[str, Logged]) -> None:
    """The figures read the log; the checks above compare with the run: the two must agree."""
    for run in logged.values():
        np.testing.assert_array_equal(run.log.positions, run.run.kept.positions)
        assert run.log.steps == run.run.tally.steps > 0
