"""troop.core.planners.orca: the preferred velocity, the obstacle polygons, the troop's known
obstacles, and ORCA itself (head-on vehicles, a disc in the way) through the loop."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.runs import simulated

from troop.config.schema import BoxConfig, Config, ObstacleSpec, OrcaPlannerConfig
from troop.core.judge import judge
from troop.core.planners import make_planner
from troop.core.planners.base import DECISION_KINDS
from troop.core.planners.orca import (
    OrcaPlanner,
    inside_polygons,
    known_discs,
    near_discs,
    polygon_vertices,
    preferred_velocities,
)
from troop.core.scenario import Scenario, build_scenario
from troop.core.sensing import KnownObstacles, exact
from troop.core.world import Obstacles

NONE_ARRIVED = np.zeros(2, dtype=bool)  # for the two-vehicle troops below
# --- the pieces ------------------------------------------------------------------------------


def test_preferred_velocity_heads_for_the_goal_at_the_step_slower_within_one_step():
    positions = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [5.0, 5.0]])
    targets = np.array([[3.0, 4.0], [1.0, 1.05], [9.0, 9.0], [5.0, 5.0]])
    steps = np.array([0.2, 0.1, 0.1, 0.1])
    arrived = np.array([False, False, True, False])
    v = preferred_velocities(positions, targets, steps, 0.1, arrived)
    # 0: distance 5, speed 0.2 / 0.1 = 2 along (3, 4) / 5; 1: 0.05 away, reaches it in one step
    # 2: arrived, at rest; 3: at its goal, at rest (no 0 / 0)
    np.testing.assert_allclose(v, [[1.2, 1.6], [0.0, 0.5], [0.0, 0.0], [0.0, 0.0]], atol=1e-12)


def test_polygons_circumscribe_their_discs_counter_clockwise():
    centres, radii = np.array([[1.0, -2.0], [0.0, 0.0]]), np.array([1.5, 0.5])
    vertices = polygon_vertices(centres, radii, 4)
    # a square around a disc of radius 1.5: corners at 1.5 sqrt(2), the first at angle 0
    s = 1.5 * math.sqrt(2.0)
    np.testing.assert_allclose(
        vertices[0], [[1.0 + s, -2.0], [1.0, -2.0 + s], [1.0 - s, -2.0], [1.0, -2.0 - s]]
    )
    for polygon, centre, radius in zip(vertices, centres, radii, strict=True):
        edges = np.roll(polygon, -1, axis=0) - polygon
        area = 0.5 * np.sum(polygon[:, 0] * edges[:, 1] - polygon[:, 1] * edges[:, 0])
        assert area > 0  # counter-clockwise
        midpoints = polygon + edges / 2
        np.testing.assert_allclose(np.linalg.norm(midpoints - centre, axis=1), radius)


def test_inside_a_polygon_by_hand():
    centres, radii = np.array([[0.0, 0.0]]), np.array([1.0])
    points = np.array(
        [
            [0.99, 0.0],  # toward a vertex, inside the disc
            [1.0 / math.cos(math.pi / 8) - 1e-9, 0.0],  # just inside the vertex
            [1.0 / math.cos(math.pi / 8) + 1e-9, 0.0],  # just beyond it
            [1.0 * math.cos(math.pi / 8) - 1e-9, 1.0 * math.sin(math.pi / 8)],  # edge midpoint
            [1.0 * math.cos(math.pi / 8) + 1e-6, 1.0 * math.sin(math.pi / 8)],  # beyond the edge
            [5.0, 5.0],
        ]
    )
    inside = inside_polygons(points, centres, radii, 8)
    assert inside.tolist() == [True, True, False, True, False, False]


@settings(max_examples=60, deadline=None)
@given(
    st.integers(3, 24),
    st.lists(  # polar around the first centre, near its polygon's edges
        st.tuples(st.floats(-math.pi, math.pi), st.floats(0.8, 2.5)), min_size=1, max_size=20
    ),
)
def test_inside_a_polygon_is_inside_every_edge_half_plane(sides, polar):
    centres, radii = np.array([[0.5, -0.25], [-1.0, 1.0]]), np.array([1.2, 0.7])
    angle, distance = np.array(polar).T
    points = centres[0] + distance[:, None] * np.stack([np.cos(angle), np.sin(angle)], -1)
    vertices = polygon_vertices(centres, radii, sides)  # (n, sides, 2)
    edges = np.roll(vertices, -1, axis=1) - vertices
    to_point = points[:, None, None, :] - vertices  # (k, n, sides, 2)
    cross = edges[..., 0] * to_point[..., 1] - edges[..., 1] * to_point[..., 0]
    margin = cross.min(axis=2)  # > 0: left of every edge of a counter-clockwise polygon
    clear = np.abs(margin).min(axis=1) > 1e-9  # not on an edge of either polygon
    expected = (margin >= 0).any(axis=1)
    got = inside_polygons(points, centres, radii, sides)
    assert got[clear].tolist() == expected[clear].tolist()


def test_the_troop_plans_with_the_union_of_what_its_vehicles_know():
    centres = np.array([[0.0, 0.0], [4.0, 0.0], [8.0, 0.0]])
    widths, weights = np.array([1.0, 2.0, 1.5]), np.ones(3)
    full = known_discs(KnownObstacles(None, centres, widths, weights), 2.0)
    np.testing.assert_array_equal(full[0], centres)
    np.testing.assert_array_equal(full[1], [2.0, 4.0, 3.0])
    known = np.array([[True, False, False], [True, False, True]])
    some = known_discs(KnownObstacles(known, centres, widths, weights), 1.0)
    np.testing.assert_array_equal(some[0], centres[[0, 2]])  # obstacle 1: nobody knows it
    np.testing.assert_array_equal(some[1], [1.0, 1.5])
    # each vehicle's own estimates: the mean over the vehicles that know the obstacle
    own = np.stack([centres + 0.5, centres - 0.25])
    own_widths = np.stack([widths, widths + 1.0])
    pooled = known_discs(KnownObstacles(known, own, own_widths, weights), 1.0)
    np.testing.assert_allclose(pooled[0], [[0.125, 0.125], [7.75, -0.25]])
    np.testing.assert_allclose(pooled[1], [1.5, 2.5])


def test_near_discs_are_those_within_twice_the_reach_of_a_vehicle_by_hand():
    positions = np.array([[0.0, 0.0], [20.0, 0.0]])
    centres = np.array([[0.0, 7.0], [0.0, 7.2], [20.0, -6.0], [10.0, 0.0]])
    radii = np.full(4, 1.0)  # squares: circumradius sqrt(2)
    near = near_discs(positions, centres, radii, 4, reach=2.8)  # within 5.6 + 1.414
    assert near.tolist() == [True, False, True, False]


# --- ORCA through the loop -------------------------------------------------------------------


@pytest.fixture
def orca_scenario(compose_config: Callable[..., Config]) -> Callable[..., tuple[Scenario, Config]]:
    """orca_scenario(starts, goals, fixed) -> a scenario without random obstacles, equal steps
    0.1, Step 10 off (safe_distance 0: only ORCA keeps vehicles apart), and planner=orca."""

    def make(starts, goals, fixed=()) -> tuple[Scenario, Config]:
        config = compose_config("planner=orca")
        base = config.scenario
        scenario = replace(
            base,
            name="orca",
            workspace=BoxConfig(lower=[-10.0, -10.0], upper=[10.0, 10.0]),
            starts=starts,
            goals=goals,
            vehicle_goal=list(range(len(goals))),
            step_range=[0.1, 0.1],
            safe_distance=0.0,
            max_steps=400,
            obstacles=replace(base.obstacles, count=0, region=None, fixed=list(fixed)),
        )
        return build_scenario(scenario, 0), config

    return make


def test_two_head_on_vehicles_keep_two_radii_apart_and_both_arrive(orca_scenario):
    scenario, config = orca_scenario([[-5.0, 0.0], [5.0, 0.0]], [[5.0, 0.0], [-5.0, 0.0]])
    tally, positions, _ = simulated(scenario, config.planner, 0)
    assert tally.all_arrived
    gaps = np.linalg.norm(positions[:, 0] - positions[:, 1], axis=1)
    assert gaps.min() >= 2 * config.planner.radius - 1e-3  # RVO2 computes in float32
    assert np.abs(positions[:, :, 1]).max() > 0.1  # they went round each other, not through


@pytest.mark.parametrize(
    "centre",
    [
        [-4.0, 0.0],  # 5 ahead: in the simulator from the start
        [5.0, 0.0],  # 14 ahead: beyond 2 reach + its circumradius, added once the vehicle moved
    ],
)
def test_a_vehicle_goes_round_a_disc_in_its_way_without_entering_its_core(orca_scenario, centre):
    disc = ObstacleSpec(centre=centre, weight=5.0, width=1.5)
    scenario, config = orca_scenario([[-9.0, 0.0]], [[9.0, 0.0]], [disc])
    tally, positions, _ = simulated(scenario, config.planner, 0)
    verdict = judge(scenario, positions, tally.arrival_step)
    assert verdict.arrived and verdict.core_entries == 0
    # the core is 1.5 wide; ORCA's agent radius keeps the centre a radius off the polygon
    assert verdict.min_core_clearance * 1.5 >= 1.5 + config.planner.radius - 1e-3


def test_the_plan_is_the_chosen_velocity_and_its_decision_data(orca_scenario):
    scenario, config = orca_scenario([[-5.0, 0.0], [5.0, 0.0]], [[5.0, 0.0], [-5.0, 0.0]])
    _, _, records = simulated(scenario, config.planner, 0)
    costs = records[40].costs
    assert costs is not None
    np.testing.assert_array_equal(costs.obstacle, np.zeros((2, 2)))
    np.testing.assert_allclose(costs.goal + costs.neighbour, costs.composite, atol=1e-12)
    # the preferred velocity: toward the goal at lambda / dt = 1
    to_goal = scenario.targets - records[40].positions
    np.testing.assert_allclose(np.linalg.norm(costs.goal, axis=1), 1.0)
    cross = costs.goal[:, 0] * to_goal[:, 1] - costs.goal[:, 1] * to_goal[:, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", costs.goal, to_goal) > 0)
    # the chosen velocity is what the vehicles did: displacement = v dt
    step = records[41].positions - records[40].positions
    np.testing.assert_allclose(step, costs.composite * scenario.dt, atol=1e-12)
    assert np.linalg.norm(costs.neighbour, axis=1).min() > 0  # ORCA changed both velocities
    assert costs.chosen.tolist() == [0, 0]  # no candidates: the logged `chosen` is 0


def test_arrived_vehicles_prefer_and_get_rest(orca_scenario):
    scenario, config = orca_scenario([[8.0, -8.0], [-5.0, 5.0]], [[8.5, -8.0], [5.0, 5.0]])
    planner = make_planner(config.planner, scenario)
    none = Obstacles(np.zeros((0, 2)), np.zeros(0), np.zeros(0))
    arrived = np.array([True, False])  # vehicle 0 starts within its goal's tolerance
    plan = planner.plan(scenario.starts, scenario.starts, scenario.targets, arrived, exact(none))
    assert plan.speeds is not None
    assert plan.speeds[0] == 0.0 and plan.costs.goal[0].tolist() == [0.0, 0.0]
    assert plan.costs.composite[0].tolist() == [0.0, 0.0]
    assert plan.speeds[1] == pytest.approx(1.0, abs=1e-6)
    assert plan.headings[1] == pytest.approx(0.0, abs=1e-6)


def test_a_planner_that_saw_other_obstacles_plans_as_a_fresh_one(orca_scenario):
    """The simulator is rebuilt when the troop's obstacles change: no trace of the old ones."""
    scenario, config = orca_scenario([[-5.0, 0.0], [5.0, 0.3]], [[5.0, 0.0], [-5.0, 0.3]])
    here = Obstacles(np.array([[0.0, 0.0]]), np.array([4.0]), np.array([1.0]))
    there = replace(here, centres=np.array([[0.0, 2.0]]))
    positions = scenario.starts
    predicted = positions + np.array([[0.1, 0.0], [-0.1, 0.0]])
    used = make_planner(config.planner, scenario)
    for obstacles in (here, there):
        used.plan(positions, predicted, scenario.targets, NONE_ARRIVED, exact(obstacles))
    again = used.plan(positions, predicted, scenario.targets, NONE_ARRIVED, exact(here))
    fresh = make_planner(config.planner, scenario).plan(
        positions, predicted, scenario.targets, NONE_ARRIVED, exact(here)
    )
    np.testing.assert_array_equal(again.costs.composite, fresh.costs.composite)
    np.testing.assert_array_equal(again.headings, fresh.headings)


def test_the_obstacle_map_is_one_inside_a_polygon_and_the_metadata_names_the_entries(
    orca_scenario,
):
    scenario, config = orca_scenario([[-5.0, 0.0]], [[5.0, 0.0]])
    planner = make_planner(config.planner, scenario)
    assert isinstance(planner, OrcaPlanner) and planner.contour is None
    assert isinstance(config.planner, OrcaPlannerConfig)
    obstacles = Obstacles(np.array([[2.0, 2.0]]), np.array([4.0]), np.array([1.5]))
    points = np.array([[[2.0, 2.0], [3.4, 2.0]], [[2.0, 3.6], [9.0, 9.0]]])
    field = planner.obstacle_field(points, obstacles)
    assert field.tolist() == [[1.0, 1.0], [0.0, 0.0]]  # 1.5 x core 1 around (2, 2)
    decision = planner.log_metadata()["decision"]
    assert decision == {"kind": "velocity", "entries": list(DECISION_KINDS["velocity"])}
