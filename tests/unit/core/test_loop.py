"""troop.simulation with troop.scenario / troop.seeding: Passino's example reproduced, determinism,
independent seeding streams, arrival, obstacle placement, and the shipped scenarios."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from troop.outcome import judge
from troop.recorder import TrajectoryRecorder
from troop.scenario import build_scenario
from troop.seeding import stream
from troop.simulation import simulate

from troop.config import (
    BoxConfig,
    ClampAt,
    ObstaclesConfig,
    ObstacleSpec,
    PerturbationConfig,
    PlannerConfig,
    ScenarioConfig,
)
from troop.errors import ScenarioError

PASSINO_OBSTACLES = [
    (20.0, 15.0),
    (8.0, 10.0),
    (10.0, 10.0),
    (12.0, 10.0),
    (24.0, 20.0),
    (18.0, 20.0),
]


def run(scenario, planner, seed):
    recorder = TrajectoryRecorder()
    summary = simulate(scenario, planner, stream(seed, "perturbation"), recorder)
    return summary, recorder


def passino_path() -> list[tuple[float, float]]:
    """Passino's published rule, in plain Python: 501 poses (the clipped pose of every step)."""
    ns, r, lam, w1, w2 = 16, 1.0, 0.1, 1.0, 1e-4
    goal = (25.0, 25.0)
    x, y = 5.0, 5.0
    path = []
    for _ in range(500):
        x, y = min(max(x, 0.0), 30.0), min(max(y, 0.0), 30.0)
        path.append((x, y))
        best_m, best_j = None, math.inf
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


def test_passino_scenario_is_his_setup(compose_config):
    config = compose_config("scenario=passino", "planner.perturbation.enabled=false")
    scenario = build_scenario(config.scenario, 0)
    assert scenario.starts.tolist() == [[5.0, 5.0]]
    assert scenario.targets.tolist() == [[25.0, 25.0]]
    assert scenario.steps.tolist() == [0.1]
    assert scenario.workspace.lower.tolist() == [0.0, 0.0]
    assert scenario.workspace.upper.tolist() == [30.0, 30.0]
    assert scenario.obstacles.centres.tolist() == [list(c) for c in PASSINO_OBSTACLES]
    assert scenario.obstacles.weights.tolist() == [1.0] * 6
    # exp(-0.8 d^2) = exp(-d^2 / v^2): 1 / v^2 = 0.8
    np.testing.assert_allclose(1.0 / scenario.obstacles.widths**2, 0.8, rtol=1e-12)
    assert config.planner.n_directions == 16
    assert config.planner.w_goal == 1e-4


def test_passino_reproduction_to_1e9(compose_config):
    config = compose_config("scenario=passino", "planner.perturbation.enabled=false")
    seed = 0
    scenario = build_scenario(config.scenario, seed)
    summary, recorder = run(scenario, config.planner, seed)
    got = recorder.positions
    assert got.shape == (501, 1, 2)
    assert summary.steps == 500
    assert recorder.outcome is not None
    assert recorder.outcome.reason == "max_steps"
    expected = np.array(passino_path())
    deviation = np.abs(got[:, 0, :] - expected).max()
    assert deviation < 1e-9, f"largest deviation from Passino's path: {deviation}"
    # sanity of the reference itself: it gets around the obstacles to the goal
    assert math.dist(expected[-1], (25.0, 25.0)) < 0.2


def test_passino_with_perturbation_differs_but_stays_near(compose_config):
    plain = compose_config("scenario=passino", "planner.perturbation.enabled=false")
    noisy = compose_config("scenario=passino")  # Passino's symmetric perturbation, on
    assert noisy.planner.perturbation.enabled
    _, deterministic = run(build_scenario(plain.scenario, 0), plain.planner, 0)
    for seed in range(3):
        _, perturbed = run(build_scenario(noisy.scenario, seed), noisy.planner, seed)
        assert perturbed.positions.shape == deterministic.positions.shape
        gap = np.linalg.norm(perturbed.positions - deterministic.positions, axis=-1)
        assert gap.max() > 1e-3  # it really is perturbed
        assert gap.max() < 0.5  # by at most 0.01 per step, so it stays close
        assert math.dist(perturbed.positions[-1, 0], (25.0, 25.0)) < 0.3


# --- determinism and seeding -------------------------------------------------------------------


def test_same_seed_same_run_different_seed_different_run(compose_config):
    config = compose_config("scenario=two_groups", "scenario.max_steps=150")
    a = run(build_scenario(config.scenario, 3), config.planner, 3)[1].positions
    b = run(build_scenario(config.scenario, 3), config.planner, 3)[1].positions
    np.testing.assert_array_equal(a, b)
    c = run(build_scenario(config.scenario, 4), config.planner, 4)[1].positions
    assert a.shape != c.shape or not np.array_equal(a, c)
    # the same scenario but another perturbation stream: the paths differ too
    scenario = build_scenario(config.scenario, 3)
    d = run(scenario, config.planner, 5)[1].positions
    assert a.shape != d.shape or not np.array_equal(a, d)


def test_obstacle_count_does_not_change_the_speeds(compose_config):
    eight = build_scenario(compose_config("scenario=two_groups").scenario, 7)
    three = build_scenario(
        compose_config("scenario=two_groups", "scenario.obstacles.count=3").scenario, 7
    )
    assert len(eight.obstacles) == 8
    assert len(three.obstacles) == 3
    np.testing.assert_array_equal(eight.steps, three.steps)
    assert np.all((eight.steps >= 0.1) & (eight.steps <= 0.2))
    assert len(set(eight.steps.tolist())) == 4  # random speeds, one per vehicle


def test_obstacle_count_does_not_change_the_generated_layout(compose_config):
    overrides = ("scenario=swarm", "scenario.layout.n_vehicles=50")
    a = build_scenario(compose_config(*overrides).scenario, 2)
    b = build_scenario(compose_config(*overrides, "scenario.obstacles.count=2").scenario, 2)
    np.testing.assert_array_equal(a.starts, b.starts)
    np.testing.assert_array_equal(a.targets, b.targets)
    np.testing.assert_array_equal(a.steps, b.steps)


def test_streams_differ_by_purpose_and_by_seed():
    draws = {
        (seed, purpose): tuple(stream(seed, purpose).random(4).tolist())
        for seed in (0, 1)
        for purpose in ("obstacles", "speeds", "perturbation", "layout")
    }
    assert len(set(draws.values())) == len(draws)


# --- arrival -----------------------------------------------------------------------------------


def arrival_scenario(**overrides) -> ScenarioConfig:
    # vehicle 0: straight up from (0,0) to (0, 3.05), 0.1 per step: within 1.0 after 21 steps
    # vehicle 1: far away, 1.55 from its goal: within 1.0 after 6 steps
    base = {
        "name": "arrival",
        "workspace": BoxConfig(lower=[-10.0, -10.0], upper=[10.0, 10.0]),
        "starts": [[0.0, 0.0], [8.0, -8.0]],
        "goals": [[0.0, 3.05], [8.0, -6.45]],
        "vehicle_goal": [0, 1],
        "step_range": [0.1, 0.1],
        "goal_tolerance": 1.0,
        "max_steps": 100,
        "obstacles": ObstaclesConfig(count=0),
    }
    base.update(overrides)
    return ScenarioConfig(**base)


def test_arrived_vehicle_holds_still_and_run_ends_when_all_arrived():
    scenario = build_scenario(arrival_scenario(), 0)
    planner = PlannerConfig(perturbation=PerturbationConfig(enabled=False))
    summary, recorder = run(scenario, planner, 0)
    positions = recorder.positions
    assert summary.arrival_step.tolist() == [21, 6]
    assert summary.steps == 21
    assert summary.outcome.reason == "all arrived"
    assert recorder.outcome is not None and recorder.outcome.complete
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


def test_arrived_vehicle_holds_still_with_perturbation_on():
    scenario = build_scenario(arrival_scenario(), 1)
    summary, recorder = run(scenario, PlannerConfig(), 1)
    positions = recorder.positions
    k = int(summary.arrival_step[1])
    assert 0 < k < summary.steps
    assert np.all(positions[k:, 1] == positions[k, 1])
    assert summary.outcome.reason == "all arrived"


def test_vehicle_starting_at_its_goal_never_moves():
    config = arrival_scenario(goals=[[0.0, 3.05], [8.0, -7.5]])  # vehicle 1 is 0.5 away
    summary, recorder = run(build_scenario(config, 0), PlannerConfig(), 0)
    assert summary.arrival_step[1] == 0
    assert np.all(recorder.positions[:, 1] == [8.0, -8.0])


def test_without_tolerance_the_run_takes_max_steps():
    config = arrival_scenario(goal_tolerance=None, max_steps=30)
    summary, recorder = run(build_scenario(config, 0), PlannerConfig(), 0)
    assert summary.steps == 30
    assert summary.outcome.reason == "max_steps"
    assert summary.arrival_step.tolist() == [-1, -1]
    assert recorder.positions.shape == (31, 2, 2)


@pytest.mark.parametrize("clamp_at", list(ClampAt))
def test_positions_are_clipped_into_the_workspace(clamp_at):
    # the goal sits on the right edge: the vehicle keeps stepping over it
    config = arrival_scenario(
        starts=[[9.5, 0.0]],
        goals=[[10.0, 0.0]],
        vehicle_goal=[0],
        goal_tolerance=None,
        max_steps=20,
        clamp_at=clamp_at,
    )
    planner = PlannerConfig(perturbation=PerturbationConfig(enabled=False))
    summary, recorder = run(build_scenario(config, 0), planner, 0)
    x = recorder.positions[:, 0, 0]
    assert summary.steps == 20
    assert x[:-1].max() == pytest.approx(10.0, abs=1e-9)  # it does reach the edge
    if clamp_at is ClampAt.start:
        # clipped before every step's planning: every planned-from pose is inside
        assert np.all(x[:-1] <= 10.0)
        assert x[-1] <= 10.0 + 0.1 + 1e-9
    else:
        assert np.all(x <= 10.0)


# --- random obstacles ----------------------------------------------------------------------------


def check_placement_rule(scenario, obstacles_config, region, n_fixed=0):
    obs = scenario.obstacles
    assert len(obs) == n_fixed + obstacles_config.count
    centres, widths = obs.centres.tolist(), obs.widths.tolist()
    for i, j in itertools.combinations(range(len(obs)), 2):
        if i < n_fixed and j < n_fixed:
            continue  # hand-placed obstacles are not subject to the rule
        apart = math.dist(centres[i], centres[j])
        assert apart >= widths[i] + widths[j] + obstacles_config.gap, (i, j, apart)
    keep_clear = [*scenario.starts.tolist(), *scenario.goals.tolist(), *scenario.targets.tolist()]
    lo_c, hi_c = obstacles_config.weight_range
    lo_v, hi_v = obstacles_config.width_range
    for i in range(n_fixed, len(obs)):
        for p in keep_clear:
            assert (
                math.dist(p, centres[i])
                >= scenario.core_radius * widths[i] + obstacles_config.clearance
            )
        assert lo_c <= obs.weights[i] <= hi_c
        assert lo_v <= widths[i] <= hi_v
        x, y = centres[i]
        assert region.lower[0] <= x <= region.upper[0]
        assert region.lower[1] <= y <= region.upper[1]


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5, 13, 99])
def test_two_groups_obstacles_honour_the_placement_rule(compose_config, seed):
    config = compose_config("scenario=two_groups")
    scenario = build_scenario(config.scenario, seed)
    check_placement_rule(scenario, config.scenario.obstacles, config.scenario.obstacles.region)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_swarm_obstacles_honour_the_placement_rule(compose_config, seed):
    config = compose_config("scenario=swarm", "scenario.layout.n_vehicles=50")
    scenario = build_scenario(config.scenario, seed)
    ws = scenario.workspace
    region = BoxConfig(lower=ws.lower.tolist(), upper=ws.upper.tolist())
    check_placement_rule(scenario, config.scenario.obstacles, region)


def test_random_obstacles_keep_the_gap_to_fixed_ones():
    fixed = ObstacleSpec(centre=[0.0, 0.0], weight=3.0, width=2.0)
    obstacles = ObstaclesConfig(count=5, fixed=[fixed])
    config = arrival_scenario(obstacles=obstacles, starts=[[-9.0, -9.0]], goals=[[9.0, 9.0]])
    config.vehicle_goal = [0]
    for seed in range(4):
        scenario = build_scenario(config, seed)
        assert scenario.obstacles.centres[0].tolist() == [0.0, 0.0]
        assert scenario.obstacles.weights[0] == 3.0
        assert scenario.obstacles.widths[0] == 2.0
        check_placement_rule(scenario, obstacles, config.workspace, n_fixed=1)


def test_impossible_obstacles_raise_a_scenario_error(compose_config):
    config = compose_config(
        "scenario=two_groups", "scenario.obstacles.count=50", "scenario.obstacles.gap=5"
    )
    with pytest.raises(ScenarioError, match=r"scenario\.obstacles"):
        build_scenario(config.scenario, 0)


# --- the shipped scenarios -----------------------------------------------------------------------


def test_two_groups_succeeds_on_at_least_19_of_20_seeds(compose_config):
    config = compose_config("scenario=two_groups")
    failures = []
    for seed in range(20):
        scenario = build_scenario(config.scenario, seed)
        summary, recorder = run(scenario, config.planner, seed)
        verdict = judge(scenario, recorder.positions, summary.arrival_step)
        if not verdict.success:
            failures.append((seed, verdict))
    assert len(failures) <= 1, failures


def test_swarm_layout_builds_and_runs(compose_config):
    config = compose_config(
        "scenario=swarm", "scenario.layout.n_vehicles=50", "scenario.max_steps=5"
    )
    n_groups = config.scenario.layout.n_groups
    scenario = build_scenario(config.scenario, 0)
    ws = scenario.workspace
    assert scenario.n_vehicles == 50
    assert scenario.starts.shape == scenario.targets.shape == (50, 2)
    assert scenario.goals.shape == (n_groups, 2)
    assert np.all(ws.contains(scenario.starts))
    assert np.all(ws.contains(scenario.targets))
    assert np.all(ws.contains(scenario.goals))
    groups = [i % n_groups for i in range(50)]
    assert scenario.vehicle_group.tolist() == groups
    assert scenario.vehicle_goal.tolist() == groups
    # every vehicle has its own start slot and its own goal slot, `spacing` apart
    spacing = config.scenario.layout.spacing
    for points in (scenario.starts.tolist(), scenario.targets.tolist()):
        closest = min(math.dist(p, q) for p, q in itertools.combinations(points, 2))
        assert closest >= spacing - 1e-9
    # starts in the bottom third, goals in the top third
    third = (ws.upper[1] - ws.lower[1]) / 3.0
    assert np.all(scenario.starts[:, 1] < ws.lower[1] + third)
    assert np.all(scenario.targets[:, 1] > ws.upper[1] - third)
    # goal areas side by side: each target is nearer its own group's goal than any other's
    for i, target in enumerate(scenario.targets.tolist()):
        nearest = min(range(n_groups), key=lambda g: math.dist(target, scenario.goals[g]))
        assert nearest == groups[i]

    summary, recorder = run(scenario, config.planner, 0)
    assert summary.steps == 5
    assert recorder.positions.shape == (6, 50, 2)
    assert np.all(np.isfinite(recorder.positions))
    assert np.all(ws.contains(recorder.positions))
    moved = np.linalg.norm(recorder.positions[-1] - recorder.positions[0], axis=1)
    assert np.all(moved > 0.0)
