"""troop.core.planners.literal (planner=paper_literal): the pseudo-code's Step 10 on consecutive
pairs, one plan step by hand, and the vectorised plan against a plain sequential reference."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.runs import simulated

from troop.config.schema import (
    ClampAt,
    Config,
    LiteralPlannerConfig,
    ObstacleSpec,
    ScenarioConfig,
)
from troop.core.behaviour import consecutive_pair_shift
from troop.core.loop import clamp_at
from troop.core.planners import make_planner
from troop.core.planners.literal import LiteralPlanner
from troop.core.scenario import Scenario, build_scenario
from troop.core.seeding import stream
from troop.core.sensing import exact

# --- Step 10: consecutive pairs, x_i alone ------------------------------------------------------


def test_two_vehicles_by_hand() -> None:
    # x_0 = (0, 0), x_1 = (0.3, 0.4): ||x_0 - x_1|| = 0.5 <= 0.8. |dx| = 0.3 < |dy| = 0.4, so the
    # shift is along y, away from x_1 (which is above): x_0 -> (0, 0 - 0.2). x_1 stays.
    got = consecutive_pair_shift(np.array([[0.0, 0.0], [0.3, 0.4]]), np.ones(2, bool), 0.8, 0.2)
    np.testing.assert_allclose(got, [[0.0, -0.2], [0.3, 0.4]], atol=1e-15)
    # x_1 = (-0.4, 0.3): |dx| = 0.4 > |dy|, x_1 to the left: x_0 -> (0 + 0.2, 0)
    got = consecutive_pair_shift(np.array([[0.0, 0.0], [-0.4, 0.3]]), np.ones(2, bool), 0.8, 0.2)
    np.testing.assert_allclose(got, [[0.2, 0.0], [-0.4, 0.3]], atol=1e-15)


def test_the_threshold_is_inclusive_euclidean_distance() -> None:
    movable = np.ones(2, bool)
    at = np.array([[0.0, 0.0], [0.0, 0.5]])  # exactly 0.5 apart: "<= threshold" shifts
    np.testing.assert_allclose(consecutive_pair_shift(at, movable, 0.5, 0.2)[0], [0.0, -0.2])
    # 0.6 and 0.6 along the axes (each below 0.8) but 0.849 apart: no shift
    apart = np.array([[0.0, 0.0], [0.6, 0.6]])
    np.testing.assert_array_equal(consecutive_pair_shift(apart, movable, 0.8, 0.2), apart)


def test_a_parked_vehicle_is_not_moved_and_the_other_is() -> None:
    positions = np.array([[0.0, 0.0], [0.3, 0.4]])
    parked_first = consecutive_pair_shift(positions, np.array([False, True]), 0.8, 0.2)
    np.testing.assert_array_equal(parked_first, positions)  # x_1 is never moved by its pair
    parked_second = consecutive_pair_shift(positions, np.array([True, False]), 0.8, 0.2)
    np.testing.assert_allclose(parked_second, [[0.0, -0.2], [0.3, 0.4]], atol=1e-15)


def test_coincident_and_tied_pairs_move_x_i_toward_minus_x() -> None:
    movable = np.ones(2, bool)
    coincident = np.array([[1.0, 1.0], [1.0, 1.0]])
    np.testing.assert_allclose(consecutive_pair_shift(coincident, movable, 0.8, 0.2)[0], [0.8, 1])
    tied = np.array([[0.0, 0.0], [0.3, 0.3]])  # |dx| = |dy|: the x axis
    np.testing.assert_allclose(consecutive_pair_shift(tied, movable, 0.8, 0.2)[0], [-0.2, 0.0])


def test_safe_distance_zero_switches_it_off() -> None:
    coincident = np.zeros((2, 2))
    np.testing.assert_array_equal(
        consecutive_pair_shift(coincident, np.ones(2, bool), 0.0, 0.2), coincident
    )


def test_a_three_vehicle_chain_moves_only_x0_and_x1() -> None:
    # pair (0, 1): diff (0.5, 0.1), 0.51 apart: along x, away from x_1: x_0 -> (-0.2, 0).
    # pair (1, 2): diff (0.1, 0.5), 0.51 apart: along y, away from x_2: x_1 -> (0.5, 0.1 - 0.2).
    # x_2 is nobody's x_i; pair (0, 1) read x_1 before pair (1, 2) moved it.
    positions = np.array([[0.0, 0.0], [0.5, 0.1], [0.6, 0.6]])
    got = consecutive_pair_shift(positions, np.ones(3, bool), 0.8, 0.2)
    np.testing.assert_allclose(got, [[-0.2, 0.0], [0.5, -0.1], [0.6, 0.6]], atol=1e-15)


def shift_in_order(x: list[list[float]], movable: list[bool], safe: float, shift: float) -> None:
    """Steps 8-12 in plain Python: i = 0..m-2 in order, x_i moved in place."""
    for i in range(len(x) - 1):
        (ax, ay), (bx, by) = x[i], x[i + 1]
        if movable[i] and math.dist(x[i], x[i + 1]) <= safe:
            axis = 0 if abs(bx - ax) >= abs(by - ay) else 1
            x[i][axis] += -shift if x[i + 1][axis] - x[i][axis] >= 0.0 else shift


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.booleans()),
        min_size=2,
        max_size=8,
    ),
    st.floats(0.1, 1.5),
    st.floats(0.01, 1.0),
)
def test_all_pairs_at_once_equal_the_pairs_in_order(
    rows: list[tuple[float, float, bool]], safe: float, shift: float
) -> None:
    x = [[a, b] for a, b, _ in rows]
    movable = [m for _, _, m in rows]
    got = consecutive_pair_shift(np.array(x), np.array(movable), safe, shift)
    shift_in_order(x, movable, safe, shift)
    np.testing.assert_array_equal(got, np.array(x))


# --- one plan step by hand ------------------------------------------------------------------------


@pytest.fixture
def literal(compose_config: Callable[..., Config]) -> Callable[..., Config]:
    def make(*overrides: str) -> Config:
        return compose_config("planner=paper_literal", *overrides)

    return make


def test_one_sequential_plan_step_by_hand(
    literal: Callable[..., Config], arrival_scenario: Callable[..., ScenarioConfig]
) -> None:
    """N = 4 (theta = 0, pi/2, pi, 3 pi/2), r = 1, w1 = w2 = 1, one obstacle c = 8, v = 1 at
    (-0.3, 1.2). Vehicle 0 at (0, 0), goal (0, 10); its contour points and
      g = ||x - goal||          M_p = 8 exp(-||x - (-0.3, 1.2)||^2)        J
      (1, 0):  sqrt(101) = 10.049876   d^2 = 1.69 + 1.44 = 3.13: 0.349742   10.399618
      (0, 1):  9                       d^2 = 0.09 + 0.04 = 0.13: 7.024763   16.024763
      (-1, 0): 10.049876               d^2 = 0.49 + 1.44 = 1.93: 1.161186   11.211061
      (0, -1): 11                      d^2 = 0.09 + 4.84 = 4.93: 0.057812   11.057812
    so it heads east (theta = 0) and moves lambda = 0.1 to (0.1, 0). Vehicle 1 at (5, 0), goal
    (5, 10), plans next (Step 7): the obstacle is 5.434 > r + 4 v = 5 away, dropped by the cutoff,
    so J = g = (10.049876, 9, 10.049876, 11) whatever vehicle 0 did: north, to (5, 0.1)."""
    config = literal("planner.n_directions=4", "planner.perturbation.enabled=false")
    spec = ObstacleSpec(centre=[-0.3, 1.2], weight=8.0, width=1.0)
    scenario_config = arrival_scenario(
        starts=[[0.0, 0.0], [5.0, 0.0]], goals=[[0.0, 10.0], [5.0, 10.0]], max_steps=1
    )
    scenario_config = replace(
        scenario_config, obstacles=replace(scenario_config.obstacles, fixed=[spec])
    )
    scenario = build_scenario(scenario_config, 0)
    planner = make_planner(config.planner, scenario)
    none_arrived = np.zeros(len(scenario.starts), dtype=bool)
    plan = planner.plan(
        scenario.starts,
        scenario.starts,
        scenario.targets,
        none_arrived,
        exact(scenario.world.obstacles),
    )
    root101 = math.sqrt(101.0)
    np.testing.assert_allclose(plan.costs.goal, [[root101, 9, root101, 11]] * 2, rtol=1e-12)
    hand = [0.349742, 7.024763, 1.161186, 0.057812]
    np.testing.assert_allclose(plan.costs.obstacle, [hand, [0, 0, 0, 0]], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(plan.costs.neighbour, np.zeros((2, 4)))
    composite = [[10.399618, 16.024763, 11.211061, 11.057812], [root101, 9, root101, 11]]
    np.testing.assert_allclose(plan.costs.composite, composite, rtol=0, atol=1e-6)
    assert plan.costs.chosen.tolist() == [0, 1]
    _, positions, _ = simulated(scenario, config.planner, 0)
    np.testing.assert_allclose(positions[-1], [[0.1, 0.0], [5.0, 0.1]], atol=1e-15)


def test_it_clamps_at_the_start_whatever_the_scenario_says(
    literal: Callable[..., Config],
) -> None:
    config = literal("scenario.clamp_at=end")
    scenario = build_scenario(config.scenario, 0)
    planner = make_planner(config.planner, scenario)
    assert isinstance(planner, LiteralPlanner)
    assert clamp_at(scenario, planner) is ClampAt.start
    assert planner.log_metadata()["step10"] == "consecutive pairs, x_i alone"


# --- Step 7: one vehicle after another ------------------------------------------------------------


Peak = tuple[float, float, float, float]  # centre x, centre y, width v, weight c


def best_direction(
    x: list[float], target: list[float], peaks: list[Peak], p: LiteralPlannerConfig
) -> int:
    """Steps 3-5 for one vehicle: they read its position, its goal and the obstacles alone."""
    best, best_j = 0, math.inf
    for k in range(p.n_directions):
        theta = k * (2.0 * math.pi / p.n_directions)
        px = x[0] + p.contour_radius * math.cos(theta)
        py = x[1] + p.contour_radius * math.sin(theta)
        g = math.dist((px, py), target)
        o = sum(c * math.exp(-((px - a) ** 2 + (py - b) ** 2) / v**2) for a, b, v, c in peaks)
        j = p.w_goal * g + p.w_obstacle * o
        if j < best_j:  # strict: ties to the lowest index
            best, best_j = k, j
    return best


def sequential_run(scenario: Scenario, config: Config) -> tuple[np.ndarray, list[list[int]], int]:
    """The pseudo-code in plain Python, one vehicle after another: each plans from the troop as
    it stands (the others already moved this step), moves lambda_i plus its perturbation, and
    only then the next plans; then Step 10 on consecutive pairs in order. The perturbation
    stream is drawn as the loop draws it: one (2, m) block per step. -> (K+1, m, 2) poses, the
    chosen index of each moving vehicle per step, and how many Step 10 shifts happened."""
    p = config.planner
    assert isinstance(p, LiteralPlannerConfig)
    (x0, y0), (x1, y1) = scenario.world.workspace.lower, scenario.world.workspace.upper
    obstacles = scenario.world.obstacles
    peaks = [
        (a, b, v, c)
        for (a, b), v, c in zip(
            obstacles.centres.tolist(), obstacles.widths, obstacles.weights, strict=True
        )
    ]
    targets, steps = scenario.targets.tolist(), scenario.steps.tolist()
    tolerance = scenario.goal_tolerance
    assert tolerance is not None
    rng = stream(config.seed, "perturbation")
    x = scenario.starts.tolist()
    m = len(x)
    arrived = [math.dist(q, t) <= tolerance for q, t in zip(x, targets, strict=True)]
    poses, chosen, shifts = [], [], 0
    for _ in range(scenario.max_steps):
        if all(arrived):
            break
        x = [[min(max(a, x0), x1), min(max(b, y0), y1)] for a, b in x]  # clamp at the start
        poses.append([list(q) for q in x])
        u = rng.random((2, m))
        picked = []
        for i in range(m):
            if arrived[i]:
                continue
            k = best_direction(x[i], targets[i], peaks, p)
            theta = k * (2.0 * math.pi / p.n_directions)
            dl, dtheta = p.perturbation.fraction * steps[i] * u[0, i], 2.0 * math.pi * u[1, i]
            x[i][0] += steps[i] * math.cos(theta) + dl * math.cos(theta + dtheta)
            x[i][1] += steps[i] * math.sin(theta) + dl * math.sin(theta + dtheta)
            picked.append(k)
        before = [list(q) for q in x]
        shift_in_order(x, [not a for a in arrived], scenario.safe_distance, p.shift)
        shifts += sum(q != r for q, r in zip(before, x, strict=True))
        arrived = [
            a or math.dist(q, t) <= tolerance for a, q, t in zip(arrived, x, targets, strict=True)
        ]
        chosen.append(picked)
    poses.append(x)
    return np.array(poses), chosen, shifts


def test_planning_at_once_equals_one_vehicle_after_another(
    literal: Callable[..., Config],
) -> None:
    # two_groups seed 3: vehicles 1 and 3 arrive, vehicle 0 then keeps meeting parked vehicle 1
    config = literal("seed=3", "scenario.max_steps=250", "planner.obstacle_cutoff=null")
    scenario = build_scenario(config.scenario, 3)
    expected, expected_chosen, shifts = sequential_run(scenario, config)
    _, got, records = simulated(scenario, config.planner, 3)
    assert shifts > 10 and expected.shape == got.shape == (251, 4, 2)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    for record, picked in zip(records[:-1], expected_chosen, strict=True):
        assert record.costs is not None
        assert record.costs.chosen[~record.state.arrived].tolist() == picked
