"""troop.core.planners: contour sampling, the goal / obstacle / neighbour terms and the choice."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from troop.app.configs import compose_config
from troop.config.schema import (
    Config,
    ContourPlannerConfig,
    GoalCost,
    ObstacleCombine,
    PerturbationConfig,
    PerturbationSide,
    Precision,
)
from troop.core.geometry import sample_contour, unit_vectors
from troop.core.planners import make_planner
from troop.core.planners.base import CostTerms, Plan
from troop.core.planners.contour import (
    ContourPlanner,
    contour_costs,
    goal_cost,
    neighbour_cost,
)
from troop.core.scenario import build_scenario
from troop.core.sensing import exact
from troop.core.space import contour_angles
from troop.core.world import Obstacles

# --- contour ---------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [3, 4, 16, 72])
def test_contour_angles_start_at_zero_with_even_spacing(n):
    angles = contour_angles(n)
    assert angles.shape == (n,)
    assert angles[0] == 0.0
    step = 2.0 * math.pi / n
    for m in range(n):
        assert angles[m] == pytest.approx(m * step, abs=1e-12)
    assert np.diff(angles) == pytest.approx(np.full(n - 1, step), abs=1e-12)
    assert angles[-1] < 2.0 * math.pi  # counter-clockwise, the full circle is not repeated


def test_contour_angles_sixteen_by_hand():
    angles = contour_angles(16)
    assert angles[4] == pytest.approx(math.pi / 2)
    assert angles[8] == pytest.approx(math.pi)
    assert angles[12] == pytest.approx(1.5 * math.pi)


def test_unit_vectors_are_cos_sin():
    angles = np.array([0.0, math.pi / 2, math.pi, 1.0])
    got = unit_vectors(angles)
    assert got.shape == (4, 2)
    expected = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [math.cos(1.0), math.sin(1.0)]]
    np.testing.assert_allclose(got, expected, atol=1e-15)


def test_sample_contour_points_lie_at_radius_r():
    positions = np.array([[0.0, 0.0], [5.0, -2.0], [-3.5, 7.25]])
    n, r = 8, 1.5
    directions = unit_vectors(contour_angles(n))
    points = sample_contour(positions, directions, r)
    assert points.shape == (3, n, 2)
    for i, (px, py) in enumerate(positions.tolist()):
        for m in range(n):
            theta = m * 2.0 * math.pi / n
            assert points[i, m].tolist() == pytest.approx(
                [px + r * math.cos(theta), py + r * math.sin(theta)], abs=1e-12
            )
            assert math.dist(points[i, m], (px, py)) == pytest.approx(r, abs=1e-12)


# --- goal term -------------------------------------------------------------------------------


def test_goal_cost_distance_and_squared_by_hand():
    # vehicle 0 at (0,0) aims at (3,4); vehicle 1 at (1,1) aims at (1,-4); r = 5
    positions = np.array([[0.0, 0.0], [1.0, 1.0]])
    targets = np.array([[3.0, 4.0], [1.0, -4.0]])
    directions = unit_vectors(np.array([0.0, math.pi / 2, math.pi, 1.5 * math.pi]))
    distance = goal_cost(positions, directions, 5.0, targets, GoalCost.distance)
    squared = goal_cost(positions, directions, 5.0, targets, GoalCost.squared)
    assert distance.shape == squared.shape == (2, 4)
    # vehicle 0's points (5,0), (0,5), (-5,0), (0,-5): squared 4+16, 9+1, 64+16, 9+81
    # vehicle 1's points (6,1), (1,6), (-4,1), (1,-4): squared 25+25, 100, 25+25, 0
    expected_sq = [[20.0, 10.0, 80.0, 90.0], [50.0, 100.0, 50.0, 0.0]]
    np.testing.assert_allclose(squared, expected_sq, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        distance, [[math.sqrt(v) for v in row] for row in expected_sq], rtol=1e-12, atol=1e-6
    )


def test_goal_cost_at_the_goal_itself_is_zero_not_nan():
    # the contour point coincides with the goal: the squared distance must not go negative
    positions = np.array([[0.1, 0.2]])
    targets = np.array([[0.1 + math.cos(1.0), 0.2 + math.sin(1.0)]])
    directions = unit_vectors(np.array([1.0]))
    distance = goal_cost(positions, directions, 1.0, targets, GoalCost.distance)
    assert np.isfinite(distance).all()
    assert distance[0, 0] == pytest.approx(0.0, abs=1e-7)


# --- neighbour term --------------------------------------------------------------------------


def neighbour_rtol(radius: float, width: float, cutoff: float, terms: int = 1) -> float:
    """The documented accuracy of the (float32) neighbour term: a kept peak's relative error is
    below ((2 r / w + cutoff)^2 + 1) 2^-23; summing `terms` peaks adds at most terms * 2^-24."""
    return ((2.0 * radius / width + cutoff) ** 2 + 1.0) * 2.0**-23 + terms * 2.0**-24


def brute_neighbour_cost(
    positions: list[list[float]],
    predicted: list[list[float]],
    n: int,
    radius: float,
    width: float,
    reach: float = math.inf,
) -> list[list[float]]:
    """Double loop over every vehicle i and every OTHER vehicle j (plain math)."""
    m = len(positions)
    cost = [[0.0] * n for _ in range(m)]
    for i in range(m):
        px, py = positions[i]
        for j in range(m):
            if j == i:
                continue
            qx, qy = predicted[j]
            if math.hypot(px - qx, py - qy) > reach:
                continue
            for k in range(n):
                theta = k * 2.0 * math.pi / n
                x = px + radius * math.cos(theta)
                y = py + radius * math.sin(theta)
                cost[i][k] += math.exp(-((x - qx) ** 2 + (y - qy) ** 2) / width**2)
    return cost


def test_neighbour_cost_matches_a_brute_force_double_loop():
    rng = np.random.default_rng(3)
    positions = rng.uniform(-2.0, 2.0, size=(7, 2))
    predicted = positions + rng.uniform(-0.2, 0.2, size=(7, 2))
    n, radius, width, cutoff = 12, 1.0, 0.8, 7.0
    # reach 1 + 7 * 0.8 = 6.6: every vehicle is within reach of every other one
    assert max(math.dist(p, q) for p in positions for q in predicted) < radius + cutoff * width
    got = neighbour_cost(
        positions, predicted, unit_vectors(contour_angles(n)), radius, width, cutoff
    )
    expected = brute_neighbour_cost(positions.tolist(), predicted.tolist(), n, radius, width)
    assert got.shape == (7, n)
    rtol = neighbour_rtol(radius, width, cutoff, terms=6)
    np.testing.assert_allclose(got, expected, rtol=rtol, atol=1e-30)
    assert np.all(got > 0.0)


def test_neighbour_cost_brute_force_with_the_cutoff_in_a_spread_troop():
    rng = np.random.default_rng(11)
    positions = rng.uniform(-6.0, 6.0, size=(30, 2))
    predicted = positions + rng.uniform(-0.3, 0.3, size=(30, 2))
    n, radius, width, cutoff = 16, 1.0, 0.5, 2.0
    got = neighbour_cost(
        positions, predicted, unit_vectors(contour_angles(n)), radius, width, cutoff
    )
    expected = brute_neighbour_cost(
        positions.tolist(), predicted.tolist(), n, radius, width, radius + cutoff * width
    )
    rtol = neighbour_rtol(radius, width, cutoff, terms=29)
    np.testing.assert_allclose(got, expected, rtol=rtol, atol=1e-30)
    # the case is not trivial: some vehicles have neighbours within reach, some have none
    assert 0 < np.count_nonzero(got.sum(axis=1)) < len(positions)  # the case is not trivially empty


def test_neighbour_cost_excludes_the_vehicle_itself():
    # a single vehicle: its own predicted position is right beside it, yet no cost at all
    positions = np.array([[0.0, 0.0]])
    predicted = np.array([[0.1, 0.0]])
    got = neighbour_cost(positions, predicted, unit_vectors(contour_angles(8)), 1.0, 0.5, 4.0)
    assert got.shape == (1, 8)
    assert np.all(got == 0.0)


def test_neighbour_cost_cutoff_outside_contributes_nothing_inside_contributes_exactly():
    radius, width, cutoff = 1.0, 0.5, 2.0
    reach = radius + cutoff * width  # 2.0
    n = 8
    directions = unit_vectors(contour_angles(n))
    # vehicle 0 at the origin; vehicle 1 predicted just outside the reach on +x, vehicle 2's
    # predicted position just inside on +y; vehicles 1 and 2 far from each other's peaks
    positions = np.array([[0.0, 0.0], [reach + 0.05, 0.0], [0.0, reach - 0.05]])
    predicted = positions.copy()

    only_outside = neighbour_cost(positions[:2], predicted[:2], directions, radius, width, cutoff)
    # outside: nothing at all, although exp(-(1.05)^2/0.25) ~ 0.012 at the nearest contour point
    assert np.all(only_outside[0] == 0.0)
    assert math.exp(-((reach + 0.05 - radius) ** 2) / width**2) > 1e-3

    got = neighbour_cost(positions, predicted, directions, radius, width, cutoff)
    qx, qy = predicted[2]
    for k in range(n):
        theta = k * 2.0 * math.pi / n
        x, y = radius * math.cos(theta), radius * math.sin(theta)
        expected = math.exp(-((x - qx) ** 2 + (y - qy) ** 2) / width**2)
        assert got[0, k] == pytest.approx(expected, rel=neighbour_rtol(radius, width, cutoff))


def test_neighbour_cost_counts_a_neighbour_predicted_exactly_on_top_of_the_vehicle():
    # ||p_0 - q_1|| = 0: every contour point is at distance r from the peak
    positions = np.array([[0.0, 0.0], [5.0, 5.0]])
    predicted = np.array([[9.0, 9.0], [0.0, 0.0]])
    got = neighbour_cost(positions, predicted, unit_vectors(contour_angles(8)), 1.0, 0.5, 4.0)
    rtol = neighbour_rtol(1.0, 0.5, 4.0)
    assert got[0] == pytest.approx(np.full(8, math.exp(-1.0 / 0.25)), rel=rtol)
    assert np.all(got[1] == 0.0)  # q_0 = (9,9) is > 1 + 4*0.5 from p_1 = (5,5)


def test_neighbour_cost_coincident_vehicles_each_see_all_the_others():
    # three vehicles on one spot: each sees the other two peaks at distance r, not its own
    positions = np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]])
    got = neighbour_cost(positions, positions, unit_vectors(contour_angles(4)), 1.0, 0.5, 4.0)
    rtol = neighbour_rtol(1.0, 0.5, 4.0, terms=2)
    np.testing.assert_allclose(got, np.full((3, 4), 2.0 * math.exp(-4.0)), rtol=rtol)


# --- contour_costs ---------------------------------------------------------------------------


def planner(**overrides: Any) -> ContourPlannerConfig:
    base: dict[str, Any] = {
        "n_directions": 12,
        "contour_radius": 1.0,
        "w_obstacle": 2.0,
        "obstacle_combine": ObstacleCombine.sum,
        "obstacle_cutoff": 4.0,
        "w_goal": 3.0,
        "goal_cost": GoalCost.distance,
        "w_neighbour": 5.0,
        "neighbour_width": 0.7,
        "neighbour_cutoff": 4.0,
        "perturbation": PerturbationConfig(
            enabled=False, fraction=0.1, side=PerturbationSide.one_sided
        ),
        "escape": compose_config().planner.escape,  # none
        "precision": Precision.float64,
    }
    base.update(overrides)
    return ContourPlannerConfig(**base)


def world() -> tuple[Obstacles, list[tuple[tuple[float, float], float, float]]]:
    spec = [((0.0, 2.0), 4.0, 1.0), ((-1.5, -0.5), 6.0, 1.8), ((2.0, 0.5), 1.5, 0.6)]
    obs = Obstacles(
        np.array([s[0] for s in spec]),
        np.array([s[1] for s in spec]),
        np.array([s[2] for s in spec]),
    )
    return obs, spec


@pytest.mark.parametrize(
    ("combine", "kind"),
    [
        (ObstacleCombine.sum, GoalCost.distance),
        (ObstacleCombine.max, GoalCost.squared),
    ],
)
def test_contour_costs_terms_are_weighted_and_composite_is_their_sum(combine, kind):
    obs, spec = world()
    positions = np.array([[0.3, 0.1], [1.0, -1.0], [-0.5, 0.8]])
    predicted = positions + np.array([[0.1, 0.0], [0.0, -0.1], [0.05, 0.05]])
    targets = np.array([[4.0, 4.0], [-3.0, 2.0], [0.0, -5.0]])
    config = planner(obstacle_combine=combine, goal_cost=kind, obstacle_cutoff=None)
    n, r = config.n_directions, config.contour_radius
    # every neighbour within reach (1 + 4 * 0.7), so the brute force needs no cutoff
    assert max(math.dist(p, q) for p in positions for q in predicted) < r + 4.0 * 0.7
    rtol = neighbour_rtol(r, config.neighbour_width, config.neighbour_cutoff, terms=2)
    terms = contour_costs(positions, predicted, targets, exact(obs), config)

    nb = brute_neighbour_cost(positions.tolist(), predicted.tolist(), n, r, config.neighbour_width)
    for i, (px, py) in enumerate(positions.tolist()):
        for k in range(n):
            theta = k * 2.0 * math.pi / n
            x, y = px + r * math.cos(theta), py + r * math.sin(theta)
            peaks = [
                c * math.exp(-((x - cx) ** 2 + (y - cy) ** 2) / v**2) for (cx, cy), c, v in spec
            ]
            m_p = sum(peaks) if combine is ObstacleCombine.sum else max(peaks)
            d2 = (x - targets[i, 0]) ** 2 + (y - targets[i, 1]) ** 2
            g = d2 if kind is GoalCost.squared else math.sqrt(d2)
            goal, obstacle, neighbour = 3.0 * g, 2.0 * m_p, 5.0 * nb[i][k]
            assert terms.goal[i, k] == pytest.approx(goal, rel=1e-10)
            assert terms.obstacle[i, k] == pytest.approx(obstacle, rel=1e-10)
            assert terms.neighbour[i, k] == pytest.approx(neighbour, rel=rtol, abs=1e-30)
            assert terms.composite[i, k] == pytest.approx(goal + obstacle + neighbour, rel=rtol)
    np.testing.assert_allclose(
        terms.composite, terms.goal + terms.obstacle + terms.neighbour, rtol=1e-15
    )
    assert np.any(terms.neighbour > 1e-3)  # the neighbour term is really exercised


def test_contour_costs_without_neighbour_weight_has_a_zero_neighbour_term():
    obs, _ = world()
    positions = np.array([[0.0, 0.0], [0.2, 0.0]])  # very close: the term would be large
    targets = np.array([[5.0, 5.0], [5.0, 5.0]])
    terms = contour_costs(positions, positions, targets, exact(obs), planner(w_neighbour=0.0))
    assert terms.neighbour.shape == (2, 12)
    assert np.all(terms.neighbour == 0.0)
    np.testing.assert_array_equal(terms.composite, terms.goal + terms.obstacle)


def test_contour_costs_goal_only_steers_straight_at_the_goal():
    # no obstacles, no neighbours, goal exactly along contour angle index 3 (90 degrees of 12)
    empty = Obstacles(np.zeros((0, 2)), np.zeros(0), np.zeros(0))
    positions = np.array([[0.0, 0.0]])
    targets = np.array([[0.0, 10.0]])
    terms = contour_costs(positions, positions, targets, exact(empty), planner(w_neighbour=0.0))
    assert np.all(terms.obstacle == 0.0)
    assert terms.chosen.tolist() == [3]


@pytest.mark.parametrize("combine", list(ObstacleCombine))
def test_obstacle_cutoff_drops_far_peaks_and_keeps_near_ones_exactly(combine):
    # r = 1, v = 0.5, cutoff 2: an obstacle counts when its centre is within 1 + 2*0.5 = 2
    radius, n = 1.0, 8
    obs = Obstacles(
        np.array([[2.05, 0.0], [0.0, 1.95], [5.0, 0.0]]), np.array([1.0, 2.0, 1.0]), np.full(3, 0.5)
    )
    positions = np.zeros((1, 2))
    targets = np.array([[0.0, 10.0]])
    only = {
        "n_directions": n,
        "w_goal": 0.0,
        "w_neighbour": 0.0,
        "w_obstacle": 1.0,
        "obstacle_combine": combine,
    }
    cut = contour_costs(
        positions, positions, targets, exact(obs), planner(obstacle_cutoff=2.0, **only)
    )
    full = contour_costs(
        positions, positions, targets, exact(obs), planner(obstacle_cutoff=None, **only)
    )
    for k in range(n):
        theta = k * 2.0 * math.pi / n
        x, y = radius * math.cos(theta), radius * math.sin(theta)
        peaks = [
            c * math.exp(-((x - cx) ** 2 + (y - cy) ** 2) / 0.25)
            for (cx, cy), c in [((2.05, 0.0), 1.0), ((0.0, 1.95), 2.0), ((5.0, 0.0), 1.0)]
        ]
        pick = sum if combine is ObstacleCombine.sum else max
        # with the cutoff only the obstacle at (0, 1.95) is left
        assert cut.obstacle[0, k] == pytest.approx(peaks[1], rel=1e-12)
        assert full.obstacle[0, k] == pytest.approx(pick(peaks), rel=1e-12)
    # the dropped ones are not negligible at the nearest contour point: exp(-(1.05)^2/0.25)
    assert full.obstacle[0, 0] - cut.obstacle[0, 0] > 1e-2


# --- choice ----------------------------------------------------------------------------------


def test_chosen_is_the_argmin_with_ties_to_the_lowest_index():
    composite = np.array(
        [
            [3.0, 1.0, 1.0, 2.0],  # tie between 1 and 2 -> 1
            [0.0, 0.0, 0.0, 0.0],  # all tied -> 0
            [5.0, 4.0, 3.0, 3.0],  # tie between 2 and 3 -> 2
            [9.0, 8.0, 7.0, -1.0],  # unique minimum at the end
            [2.0, 5.0, 2.0, 5.0],  # tie between 0 and 2 -> 0
        ]
    )
    zeros = np.zeros_like(composite)
    terms = CostTerms(goal=zeros, obstacle=zeros, neighbour=zeros, composite=composite)
    assert terms.chosen.tolist() == [1, 0, 2, 3, 0]


# --- the planner interface -------------------------------------------------------------------


def test_contour_planner_heads_for_the_cheapest_contour_point(
    compose_config: Callable[..., Config],
):
    obs, spec = world()
    config = planner()
    positions = np.array([[0.3, 0.1], [1.0, -1.0], [-0.5, 0.8]])
    predicted = positions + 0.05
    targets = np.array([[4.0, 4.0], [-3.0, 2.0], [0.0, -5.0]])
    contour = make_planner(config, build_scenario(compose_config().scenario, 0))
    assert isinstance(contour, ContourPlanner)
    assert contour.perturbation is config.perturbation
    assert contour.contour.radius == config.contour_radius
    np.testing.assert_array_equal(contour.contour.headings, contour_angles(config.n_directions))
    plan = contour.plan(positions, predicted, targets, np.zeros(len(positions), bool), exact(obs))
    assert isinstance(plan, Plan)
    expected = contour_costs(positions, predicted, targets, exact(obs), config)
    for term in ("goal", "obstacle", "neighbour", "composite"):
        np.testing.assert_array_equal(getattr(plan.costs, term), getattr(expected, term))
    step = 2.0 * math.pi / config.n_directions
    assert plan.headings.tolist() == pytest.approx([step * m for m in expected.chosen.tolist()])
    # the three vehicles do not all pick the same direction: the test tells them apart
    assert len(set(expected.chosen.tolist())) > 1
    # obstacle_field is the unweighted M_p of the planner's combination (w_obstacle = 2 here)
    points = np.array([[0.0, 2.0], [-1.5, -0.5], [5.0, 5.0]])
    field = contour.obstacle_field(points, obs)
    peaks = [
        [c * math.exp(-((x - cx) ** 2 + (y - cy) ** 2) / v**2) for (cx, cy), c, v in spec]
        for x, y in points.tolist()
    ]
    assert field.tolist() == pytest.approx([sum(p) for p in peaks], rel=1e-12)


def test_make_planner_refuses_a_schema_no_planner_implements(
    compose_config: Callable[..., Config],
):
    class Unknown(ContourPlannerConfig):
        pass

    scenario = build_scenario(compose_config().scenario, 0)
    with pytest.raises(TypeError, match="no planner implements Unknown"):
        make_planner(Unknown(**vars(planner())), scenario)
