"""troop.core.loop: Passino's example reproduced, determinism, arrival, clipping, and what the
loop hands out (one StepRecord per pose) and the tally it adds up to."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from support.runs import simulated

from troop.config.schema import ClampAt, Config, ScenarioConfig
from troop.core.judge import trajectory
from troop.core.loop import RunTally, advance, initial_state, min_separation
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.sensing import exact
from troop.core.state import StepRecord

PASSINO_OBSTACLES = [
    (20.0, 15.0),
    (8.0, 10.0),
    (10.0, 10.0),
    (12.0, 10.0),
    (24.0, 20.0),
    (18.0, 20.0),
]


def passino_path() -> list[tuple[float, float]]:
    """Passino's published rule, in plain Python: 501 poses (the clipped pose of every step)."""
    ns, r, lam, w1, w2 = 16, 1.0, 0.1, 1.0, 1e-4
    goal = (25.0, 25.0)
    x, y = 5.0, 5.0
    path = []
    for _ in range(500):
        x, y = min(max(x, 0.0), 30.0), min(max(y, 0.0), 30.0)
        path.append((x, y))
        best_m, best_j = 0, math.inf
        for m in range(1, ns + 1):
            theta = (m - 1) * 2.0 * math.pi / ns
            px, py = x + r * math.cos(theta), y + r * math.sin(theta)
            j_o = max(
                math.exp(-0.8 * ((px - ox) ** 2 + (py - oy) ** 2)) for ox, oy in PASSINO_OBSTACLES
            )
            j_g = (px - goal[0]) ** 2 + (py - goal[1]) ** 2
            j = w1 * j_o + w2 * j_g
            if j < best_j:  # strict: the first minimum wins
                best_m, best_j = m, j
        theta = (best_m - 1) * 2.0 * math.pi / ns
        x, y = x + lam * math.cos(theta), y + lam * math.sin(theta)
    path.append((x, y))
    return path


# --- Passino's example -------------------------------------------------------------------------


def test_passino_reproduction_to_1e9(compose_config: Callable[..., Config]) -> None:
    config = compose_config("scenario=passino", "planner.perturbation.enabled=false")
    scenario, got, tally = trajectory(config, 0)
    assert got.shape == (501, 1, 2)
    assert tally.steps == 500 == scenario.max_steps
    assert not tally.all_arrived  # no goal stop: the run ends at max_steps
    assert tally.arrival_step.tolist() == [-1]
    expected = np.array(passino_path())
    deviation = np.abs(got[:, 0, :] - expected).max()
    assert deviation < 1e-9, f"largest deviation from Passino's path: {deviation}"
    # sanity of the reference itself: it gets around the obstacles to the goal
    assert math.dist(expected[-1], (25.0, 25.0)) < 0.2


def test_passino_with_perturbation_differs_but_stays_near(
    compose_config: Callable[..., Config],
) -> None:
    plain = compose_config("scenario=passino", "planner.perturbation.enabled=false")
    noisy = compose_config("scenario=passino")  # Passino's symmetric perturbation, on
    assert noisy.planner.perturbation.enabled
    _, deterministic, _ = trajectory(plain, 0)
    for seed in range(3):
        _, perturbed, _ = simulated(build_scenario(noisy.scenario, seed), noisy.planner, seed)
        assert perturbed.shape == deterministic.shape
        gap = np.linalg.norm(perturbed - deterministic, axis=-1)
        assert gap.max() > 1e-3  # it really is perturbed
        assert gap.max() < 0.5  # by at most 0.01 per step, so it stays close
        assert math.dist(perturbed[-1, 0], (25.0, 25.0)) < 0.3


# --- determinism -------------------------------------------------------------------------------


def test_same_seed_same_run_different_seed_different_run(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("scenario=two_groups", "scenario.max_steps=150")
    a = simulated(build_scenario(config.scenario, 3), config.planner, 3)[1]
    b = simulated(build_scenario(config.scenario, 3), config.planner, 3)[1]
    np.testing.assert_array_equal(a, b)
    c = simulated(build_scenario(config.scenario, 4), config.planner, 4)[1]
    assert a.shape != c.shape or not np.array_equal(a, c)
    # the same scenario but another perturbation stream: the paths differ too
    scenario = build_scenario(config.scenario, 3)
    d = simulated(scenario, config.planner, 5)[1]
    assert a.shape != d.shape or not np.array_equal(a, d)


# --- what the loop hands out -------------------------------------------------------------------


def test_one_record_per_pose_with_costs_at_every_pose_but_the_last(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("scenario=two_groups", "scenario.max_steps=30")
    scenario = build_scenario(config.scenario, 2)
    tally, positions, records = simulated(scenario, config.planner, 2)
    assert [r.step for r in records] == list(range(31))
    assert all(isinstance(r, StepRecord) for r in records)
    assert all(r.costs is not None for r in records[:-1]) and records[-1].costs is None
    n = config.planner.n_directions
    assert all(r.costs.composite.shape == (4, n) for r in records[:-1] if r.costs is not None)
    assert records[-1].planner_seconds == 0.0
    assert all(r.planner_seconds > 0.0 for r in records[:-1])
    # each record's separation is that of its pose; the tally adds them up
    for r in records:
        assert r.min_separation == min_separation(r.positions)
    assert tally.steps == 30 and len(tally.planner_seconds) == 30
    assert tally.planner_seconds == [r.planner_seconds for r in records[:-1]]
    assert tally.min_separation == min(r.min_separation for r in records)
    assert tally.last is records[-1]
    np.testing.assert_array_equal(positions[0], scenario.starts)
    # the headings start toward each vehicle's goal
    to_goal = scenario.targets - scenario.starts
    np.testing.assert_allclose(records[0].headings, np.arctan2(to_goal[:, 1], to_goal[:, 0]))


def test_an_empty_tally_and_a_lone_vehicle() -> None:
    tally = RunTally()
    assert tally.steps == 0 and tally.last is None and not tally.all_arrived
    assert tally.arrival_step.shape == (0,) and tally.min_separation == math.inf
    assert min_separation(np.array([[1.0, 2.0]])) == math.inf
    assert min_separation(np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 1.0]])) == 1.0


def test_advance_moves_along_the_planned_heading_by_the_vehicles_step(
    compose_config: Callable[..., Config], arrival_scenario: Callable[..., ScenarioConfig]
) -> None:
    config = compose_config("planner.perturbation.enabled=false")
    scenario = build_scenario(arrival_scenario(step_range=[0.1, 0.3]), 4)
    state = initial_state(scenario)
    planner = make_planner(config.planner, scenario)
    perception = exact(scenario.world.obstacles)
    plan = planner.plan(
        state.positions, state.predicted, scenario.targets, state.arrived, perception
    )
    plan = replace(plan, headings=np.array([0.0, 0.5 * math.pi]))
    rng = np.random.default_rng(0)
    moved = advance(state, plan, scenario, planner, rng)
    lam = scenario.steps
    assert lam[0] != lam[1]  # random speeds, one per vehicle
    np.testing.assert_allclose(moved.positions[0], [lam[0], 0.0], atol=1e-12)
    np.testing.assert_allclose(moved.positions[1], [8.0, -8.0 + lam[1]], atol=1e-12)
    np.testing.assert_allclose(moved.displacement, moved.positions - state.positions)
    np.testing.assert_allclose(moved.predicted, moved.positions + moved.displacement)
    assert moved.headings.tolist() == [0.0, 0.5 * math.pi]


# --- arrival -----------------------------------------------------------------------------------


def test_arrived_vehicle_holds_still_and_run_ends_when_all_arrived(
    compose_config: Callable[..., Config], arrival_scenario: Callable[..., ScenarioConfig]
) -> None:
    scenario = build_scenario(arrival_scenario(), 0)
    planner = compose_config("planner.perturbation.enabled=false").planner
    tally, positions, _ = simulated(scenario, planner, 0)
    assert tally.arrival_step.tolist() == [21, 6]
    assert tally.steps == 21
    assert tally.all_arrived  # the run ends because all arrived
    assert positions.shape == (22, 2, 2)
    # vehicle 0 walked straight up 0.1 per step
    np.testing.assert_allclose(positions[:, 0, 1], 0.1 * np.arange(22), atol=1e-9)
    np.testing.assert_allclose(positions[:, 0, 0], 0.0, atol=1e-9)
    # vehicle 1 moved up to step 6, then held exactly still
    np.testing.assert_allclose(positions[6, 1], [8.0, -8.0 + 0.6], atol=1e-9)
    assert np.all(positions[6:, 1] == positions[6, 1])
    assert (
        math.dist(positions[6, 1], (8.0, -6.45)) <= 1.0 < math.dist(positions[5, 1], (8.0, -6.45))
    )


def test_arrived_vehicle_holds_still_with_perturbation_on(
    compose_config: Callable[..., Config], arrival_scenario: Callable[..., ScenarioConfig]
) -> None:
    scenario = build_scenario(arrival_scenario(), 1)
    planner = compose_config().planner
    assert planner.perturbation.enabled
    tally, positions, _ = simulated(scenario, planner, 1)
    k = int(tally.arrival_step[1])
    assert 0 < k < tally.steps
    assert np.all(positions[k:, 1] == positions[k, 1])
    assert tally.all_arrived


def test_vehicle_starting_at_its_goal_never_moves(
    compose_config: Callable[..., Config], arrival_scenario: Callable[..., ScenarioConfig]
) -> None:
    config = arrival_scenario(goals=[[0.0, 3.05], [8.0, -7.5]])  # vehicle 1 is 0.5 away
    tally, positions, _ = simulated(build_scenario(config, 0), compose_config().planner, 0)
    assert tally.arrival_step[1] == 0
    assert np.all(positions[:, 1] == [8.0, -8.0])


def test_without_tolerance_the_run_takes_max_steps(
    compose_config: Callable[..., Config], arrival_scenario: Callable[..., ScenarioConfig]
) -> None:
    config = arrival_scenario(goal_tolerance=None, max_steps=30)
    tally, positions, _ = simulated(build_scenario(config, 0), compose_config().planner, 0)
    assert tally.steps == 30
    assert not tally.all_arrived  # the run ends at max_steps
    assert tally.arrival_step.tolist() == [-1, -1]
    assert positions.shape == (31, 2, 2)


@pytest.mark.parametrize("clamp_at", list(ClampAt))
def test_positions_are_clipped_into_the_workspace(
    clamp_at: ClampAt,
    compose_config: Callable[..., Config],
    arrival_scenario: Callable[..., ScenarioConfig],
) -> None:
    # the goal sits on the right edge: the vehicle keeps stepping over it
    config = arrival_scenario(
        starts=[[9.5, 0.0]],
        goals=[[10.0, 0.0]],
        vehicle_goal=[0],
        goal_tolerance=None,
        max_steps=20,
        clamp_at=clamp_at,
    )
    planner = compose_config("planner.perturbation.enabled=false").planner
    tally, positions, _ = simulated(build_scenario(config, 0), planner, 0)
    x = positions[:, 0, 0]
    assert tally.steps == 20
    assert x[:-1].max() == pytest.approx(10.0, abs=1e-9)  # it does reach the edge
    if clamp_at is ClampAt.start:
        # clipped before every step's planning: every planned-from pose is inside
        assert np.all(x[:-1] <= 10.0)
        assert x[-1] <= 10.0 + 0.1 + 1e-9
    else:
        assert np.all(x <= 10.0)
