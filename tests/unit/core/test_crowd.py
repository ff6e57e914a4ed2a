"""scenario=crowd: the crossing layout (troop.core.crossing), max_steps derived from the layout,
the repeated safe-distance shift and the core guard (troop.core.planners.crowding) and a large
troop that arrives."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from troop.config.schema import Config, without_options_off
from troop.core.behaviour import safe_distance_shift
from troop.core.crossing import blocks, crossing_band, partner
from troop.core.judge import run_seeds
from troop.core.planners import make_planner
from troop.core.planners.crowding import (
    EDGE,
    CoreGuard,
    RepeatedShift,
    out_of_cores,
    repeated_shift,
)
from troop.core.proximity import Proximity
from troop.core.scenario import build_scenario, derived_max_steps, max_steps_bound
from troop.core.world import Obstacles, core_distances


@pytest.mark.parametrize(
    ("g", "columns"),
    [(1, [0]), (2, [1, 0]), (3, [1, 2, 0]), (4, [1, 0, 3, 2]), (5, [1, 0, 3, 4, 2])],
)
def test_every_group_parks_in_another_column(g: int, columns: list[int]) -> None:
    assert partner(g).tolist() == columns


@pytest.mark.parametrize("m", [50, 203])
def test_groups_swap_columns_and_their_flows_cross(
    compose_config: Callable[..., Config], m: int
) -> None:
    config = compose_config("scenario=crowd", f"scenario.layout.n_vehicles={m}")
    layout = config.scenario.layout
    b = blocks(layout)
    scenario = build_scenario(config.scenario, 0)
    ws = scenario.world.workspace
    assert np.all(ws.contains(scenario.starts)) and np.all(ws.contains(scenario.targets))
    column = np.floor((scenario.starts[:, 0] - ws.lower[0]) / b.column).astype(int)
    goal_column = np.floor((scenario.targets[:, 0] - ws.lower[0]) / b.column).astype(int)
    group = np.arange(m) % layout.n_groups
    assert scenario.vehicle_goal.tolist() == group.tolist()
    assert column.tolist() == group.tolist()
    assert goal_column.tolist() == partner(layout.n_groups)[group].tolist()
    # group 0 heads right, group 1 left: their flows cross
    assert np.all(scenario.targets[group == 0, 0] > scenario.starts[group == 0, 0])
    assert np.all(scenario.targets[group == 1, 0] < scenario.starts[group == 1, 0])
    # own slots, `spacing` apart at the start and `goal_spacing` apart at the goal
    for points, spacing in ((scenario.starts, layout.spacing), (scenario.targets, 3.0)):
        apart = np.linalg.norm(points[:, None] - points[None], axis=-1) + np.eye(m) * 1e9
        assert apart.min() >= spacing - 1e-9
    # random obstacles in the crossing band, between the starts and the goal areas
    band = crossing_band(b)
    assert np.all(band.contains(scenario.world.obstacles.centres))
    assert scenario.starts[:, 1].max() < band.lower[1]
    assert band.upper[1] < scenario.targets[:, 1].min()


def test_goal_slots_are_dealt_by_expected_arrival(compose_config: Callable[..., Config]) -> None:
    """The first c vehicles expected (distance to the area / lambda_i) take the top row, left to
    right in the order of their starts' x."""
    config = compose_config("scenario=crowd", "scenario.layout.n_vehicles=96")
    scenario = build_scenario(config.scenario, 3)
    cols = blocks(config.scenario.layout).cols
    members = np.flatnonzero(scenario.vehicle_goal == 0)
    eta = np.linalg.norm(scenario.goals[0] - scenario.starts[members], axis=1)
    eta /= scenario.steps[members]
    first = members[np.argsort(eta)[:cols]]
    top = scenario.targets[members, 1].max()
    assert np.all(scenario.targets[first, 1] == top)
    assert np.sum(scenario.targets[members, 1] == top) == cols
    left_to_right = first[np.argsort(scenario.targets[first, 0])]
    assert np.all(np.diff(scenario.starts[left_to_right, 0]) >= 0)  # ties: the same column


def test_max_steps_null_is_derived_from_the_longest_line() -> None:
    starts = np.array([[0.0, 0.0], [1.0, 1.0]])
    targets = np.array([[3.0, 4.0], [1.0, 2.0]])  # 5 and 1 away
    assert derived_max_steps(starts, targets, 0.1) == 100  # ceil(2 * 5 / 0.1)
    assert derived_max_steps(starts, targets, 0.3) == 34  # ceil(33.3)
    assert derived_max_steps(starts, starts, 0.1) == 1


@pytest.mark.parametrize("m", [9, 100, 1000, 10000])
def test_the_budget_bound_covers_the_derived_max_steps(
    compose_config: Callable[..., Config], m: int
) -> None:
    few = ["scenario.obstacles.count=0"] if m < 100 else []  # no room in a band 3 deep
    config = compose_config("scenario=crowd", f"scenario.layout.n_vehicles={m}", *few)
    scenario = build_scenario(config.scenario, 0)
    longest = np.linalg.norm(scenario.targets - scenario.starts, axis=1).max()
    assert scenario.max_steps == math.ceil(2 * longest / config.scenario.step_range[0])
    assert scenario.max_steps <= max_steps_bound(config.scenario)
    given = compose_config("scenario=crowd", "scenario.max_steps=7")
    assert build_scenario(given.scenario, 0).max_steps == max_steps_bound(given.scenario) == 7


def test_options_off_leave_the_logged_config_as_it_was(
    compose_config: Callable[..., Config],
) -> None:
    scenario = {"layout": {"n_vehicles": 0, "kind": "shuffled", "goal_spacing": None}}
    off = {"safe_passes": 1, "core_guard": False, "max_steps": 9}
    logged = without_options_off({"scenario": {**scenario, **off}})
    assert logged == {"scenario": {"layout": {"n_vehicles": 0}, "max_steps": 9}}
    crossing = {
        "layout": {"kind": "crossing", "goal_spacing": 3.0},
        "safe_passes": 20,
        "core_guard": True,
    }
    assert without_options_off({"scenario": crossing}) == {"scenario": crossing}
    config = compose_config("scenario=crowd")
    scenario_ = build_scenario(config.scenario, 0)
    planner = make_planner(config.planner, scenario_)
    assert isinstance(planner, RepeatedShift) and planner.passes == 20
    assert (
        isinstance(planner.inner, CoreGuard)
        and planner.inner.obstacles is scenario_.world.obstacles
    )
    unguarded = compose_config("scenario=crowd", "scenario.core_guard=false")
    planner = make_planner(unguarded.planner, build_scenario(unguarded.scenario, 0))
    assert isinstance(planner, RepeatedShift) and not isinstance(planner.inner, CoreGuard)


def test_a_repeated_shift_spreads_a_squeezed_row() -> None:
    """Three in a row 0.5 apart, safe 0.8: one pass moves the ends 0.15 out and the middle not
    at all (its two pushes cancel); repeated, the row settles 0.8 apart."""
    row = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    movable = np.ones(3, dtype=bool)
    once = safe_distance_shift(row, movable, 0.8)
    np.testing.assert_allclose(once[:, 0], [-0.15, 0.5, 1.15])
    np.testing.assert_array_equal(
        repeated_shift(safe_distance_shift, row, movable, 0.8, 1, Proximity(row)), once
    )
    settled = repeated_shift(safe_distance_shift, row, movable, 0.8, 100, Proximity(row))
    np.testing.assert_allclose(settled[:, 0], [-0.3, 0.5, 1.3], atol=1e-6)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(2, 40), passes=st.integers(1, 30))
def test_repeated_passes_move_only_movable_vehicles(seed: int, m: int, passes: int) -> None:
    """Parked vehicles never move; a troop with no pair closer than the safe distance is left
    as it is; and the result is the single shift applied until it settles or `passes` times."""
    rng = np.random.default_rng(seed)
    positions = rng.uniform(0.0, 4.0, size=(m, 2))
    movable = rng.random(m) < 0.7
    moved = repeated_shift(
        safe_distance_shift, positions, movable, 0.8, passes, Proximity(positions)
    )
    np.testing.assert_array_equal(moved[~movable], positions[~movable])
    spread = positions * 10.0  # far apart: nothing to do
    if closest(spread) > 0.8:
        assert (
            repeated_shift(safe_distance_shift, spread, movable, 0.8, passes, Proximity(spread))
            is spread
        )
    expected = positions
    for _ in range(passes):
        step = safe_distance_shift(expected, movable, 0.8)
        done = np.max(np.abs(step - expected), initial=0.0) <= 0.8e-9
        expected = step
        if done:
            break
    np.testing.assert_array_equal(moved, expected)


CORES = Obstacles(
    centres=np.array([[0.0, 0.0], [10.0, 0.0]]),
    weights=np.array([1.0, 1.0]),
    widths=np.array([1.0, 2.0]),
)


def test_the_guard_moves_a_vehicle_in_a_core_out_along_its_ray() -> None:
    """Core radius 1.5: a vehicle at (0.6, 0.8) of the first core (width 1, 1.0 from the
    centre) goes to (0.9, 1.2) (1.5); one at (10, -1) of the second (width 2, edge 3) to
    (10, -3); one at a centre goes toward +x; parked ones and ones outside stay."""
    positions = np.array([[0.6, 0.8], [10.0, -1.0], [0.0, 0.0], [0.3, 0.0], [5.0, 5.0]])
    movable = np.array([True, True, True, False, True])
    moved = out_of_cores(positions, movable, CORES, 1.5)
    grow = 1.0 + EDGE
    expected = [[0.9 * grow, 1.2 * grow], [10.0, -3.0 * grow], [1.5 * grow, 0.0], [0.3, 0.0]]
    np.testing.assert_allclose(moved[:4], expected, rtol=1e-15)
    np.testing.assert_array_equal(moved[3:], positions[3:])
    clear = positions[[4]]
    assert out_of_cores(clear, movable[[4]], CORES, 1.5) is clear


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 30), radius=st.floats(0.1, 2.0))
def test_after_the_guard_no_movable_vehicle_is_inside_a_core(
    seed: int, m: int, radius: float
) -> None:
    """Cores of these two obstacles never overlap (radius <= 2, centres 10 apart): every movable
    vehicle ends outside every core, on the edge when it was moved, and parked ones stay."""
    rng = np.random.default_rng(seed)
    positions = rng.uniform(-4.0, 14.0, size=(m, 2)) * np.array([1.0, 0.4])
    movable = rng.random(m) < 0.7
    moved = out_of_cores(positions, movable, CORES, radius)
    clearance = core_distances(moved, CORES).min(axis=1)
    assert np.all(clearance[movable] >= radius)
    np.testing.assert_array_equal(moved[~movable], positions[~movable])
    shifted = np.any(moved != positions, axis=1)
    np.testing.assert_allclose(clearance[shifted], radius * (1.0 + EDGE), rtol=1e-12)
    was_inside = core_distances(positions, CORES).min(axis=1) < radius
    assert shifted.tolist() == (was_inside & movable).tolist()


def test_the_guard_ends_each_pass_and_counts_its_moves(
    compose_config: Callable[..., Config],
) -> None:
    """Two vehicles 0.5 apart beside a core (width 1, radius 1), safe distance 0.8: the shift
    pushes the left one from 1.1 to 0.95 of the centre, inside; the guard puts it on the edge;
    repeated, the right one takes the whole push (the core none) and settles 0.8 away."""
    config = compose_config("scenario=two_groups")  # the paper's planner: troop's split shift
    paper = make_planner(config.planner, build_scenario(config.scenario, 0))
    positions = np.array([[1.1, 0.0], [1.6, 0.0]])
    movable = np.array([True, True])
    guard = CoreGuard(paper, CORES, 1.0)
    once = guard.keep_apart(positions, movable, 0.8, Proximity(positions))
    np.testing.assert_allclose(once[:, 0], [1.0 + EDGE, 1.75])
    assert guard.moved_out == 1
    settled = RepeatedShift(guard, 60).keep_apart(positions, movable, 0.8, Proximity(positions))
    np.testing.assert_allclose(settled[:, 0], [1.0 + EDGE, 1.8 + EDGE], atol=1e-6)


def closest(points: np.ndarray) -> float:
    apart = np.linalg.norm(points[:, None] - points[None], axis=-1)
    return float((apart + np.eye(len(points)) * 1e9).min())


HEAD_ON = (
    "scenario=two_groups",
    "scenario.starts=[[0,0],[0.8,0]]",
    "scenario.goals=[[6,0],[-6,0]]",
    "scenario.vehicle_goal=[0,1]",
    "scenario.obstacles.count=0",
    "scenario.max_steps=400",
    "scenario.goal_tolerance=0.5",
)


@pytest.mark.parametrize(("escape", "arrives"), [("none", False), ("random_walk", True)])
def test_a_head_on_pair_passes_only_with_the_escape_crowd_uses(
    compose_config: Callable[..., Config], escape: str, arrives: bool
) -> None:
    """Two vehicles 0.8 apart on one line, each heading for the other's side (the stalls of
    crowd at 1000 vehicles, seed 22): without an escape the faster one pushes the slower one
    back along the line (Step 10 shifts along their axis) and it never arrives in 400 steps;
    with crowd's random walk both arrive."""
    config = compose_config(*HEAD_ON, f"planner/escape={escape}")
    (verdict,) = run_seeds(config, [0])
    assert verdict.arrived is arrives
    assert compose_config("scenario=crowd").planner.escape.strategy.value == "random_walk"


def test_a_crowd_of_160_arrives_without_contacts(compose_config: Callable[..., Config]) -> None:
    """The large-troop success test on a small troop: every vehicle arrives, no pair closer
    than two radii, no core entered (troop.core.judge), with scenario=crowd's defaults."""
    config = compose_config("scenario=crowd", "scenario.layout.n_vehicles=160")
    (verdict,) = run_seeds(config, [0])
    assert verdict.arrived and verdict.contacts == 0 and verdict.core_entries == 0
    assert verdict.min_separation >= 2 * config.scenario.vehicle_radius
