"""troop.core.scenario: the shipped scenarios' setups, the obstacle placement rule and the
generated layout of a large troop."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from support.runs import simulated

from troop.config.schema import (
    BoxConfig,
    Config,
    ObstaclesConfig,
    ObstacleSpec,
    ScenarioConfig,
)
from troop.core.planners.base import Contour
from troop.core.scenario import Scenario, build_scenario, check_contour
from troop.errors import ScenarioError

PASSINO_OBSTACLES = [
    (20.0, 15.0),
    (8.0, 10.0),
    (10.0, 10.0),
    (12.0, 10.0),
    (24.0, 20.0),
    (18.0, 20.0),
]


def test_passino_scenario_is_his_setup(compose_config: Callable[..., Config]) -> None:
    config = compose_config("scenario=passino", "planner.perturbation.enabled=false")
    scenario = build_scenario(config.scenario, 0)
    assert scenario.starts.tolist() == [[5.0, 5.0]]
    assert scenario.targets.tolist() == [[25.0, 25.0]]
    assert scenario.steps.tolist() == [0.1]
    assert scenario.world.workspace.lower.tolist() == [0.0, 0.0]
    assert scenario.world.workspace.upper.tolist() == [30.0, 30.0]
    obstacles = scenario.world.obstacles
    assert obstacles.centres.tolist() == [list(c) for c in PASSINO_OBSTACLES]
    assert obstacles.weights.tolist() == [1.0] * 6
    # exp(-0.8 d^2) = exp(-d^2 / v^2): 1 / v^2 = 0.8
    np.testing.assert_allclose(1.0 / obstacles.widths**2, 0.8, rtol=1e-12)
    assert config.planner.n_directions == 16
    assert config.planner.w_goal == 1e-4


def test_the_new_scenarios_keep_two_groups_world(compose_config: Callable[..., Config]) -> None:
    """Tuning never weakens the world (README, "Scenarios"): unknown and moving have two_groups'
    obstacles and troop, unknown senses within 4 with shared memory, moving's obstacles move at
    most half the slowest vehicle's step, open_field only drops the placement rules."""
    base = compose_config("scenario=two_groups").scenario
    unknown = compose_config("scenario=unknown")
    assert replace(unknown.scenario, name=base.name) == base
    assert (unknown.sensing.range, unknown.sensing.memory.value) == (4.0, "shared")
    moving = compose_config("scenario=moving").scenario
    assert moving.obstacles.motion.value == "constant_velocity"
    assert moving.obstacles.speed_range == [0.0, base.step_range[0] / 2]
    assert replace(moving, name=base.name, obstacles=base.obstacles) == base
    static = replace(moving.obstacles, motion=base.obstacles.motion)
    assert replace(static, speed_range=base.obstacles.speed_range) == base.obstacles
    open_field = compose_config("scenario=open_field").scenario
    dropped = {"region": None, "gap": None, "clearance": 0.0}
    assert replace(open_field, name=base.name) == replace(
        base, obstacles=replace(base.obstacles, **dropped)
    )


# --- random obstacles ----------------------------------------------------------------------------


def check_placement_rule(
    scenario: Scenario, obstacles_config: ObstaclesConfig, region: BoxConfig, n_fixed: int = 0
) -> None:
    obs = scenario.world.obstacles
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
def test_two_groups_obstacles_honour_the_placement_rule(
    compose_config: Callable[..., Config], seed: int
) -> None:
    config = compose_config("scenario=two_groups")
    scenario = build_scenario(config.scenario, seed)
    region = config.scenario.obstacles.region
    assert region is not None
    check_placement_rule(scenario, config.scenario.obstacles, region)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_swarm_obstacles_honour_the_placement_rule(
    compose_config: Callable[..., Config], seed: int
) -> None:
    config = compose_config("scenario=swarm", "scenario.layout.n_vehicles=50")
    scenario = build_scenario(config.scenario, seed)
    ws = scenario.world.workspace
    region = BoxConfig(lower=ws.lower.tolist(), upper=ws.upper.tolist())
    check_placement_rule(scenario, config.scenario.obstacles, region)


def test_random_obstacles_keep_the_gap_to_fixed_ones(
    arrival_scenario: Callable[..., ScenarioConfig],
) -> None:
    fixed = ObstacleSpec(centre=[0.0, 0.0], weight=3.0, width=2.0)
    obstacles = replace(arrival_scenario().obstacles, count=5, fixed=[fixed])
    config = arrival_scenario(
        obstacles=obstacles, starts=[[-9.0, -9.0]], goals=[[9.0, 9.0]], vehicle_goal=[0]
    )
    assert config.workspace is not None
    for seed in range(4):
        scenario = build_scenario(config, seed)
        placed = scenario.world.obstacles
        assert placed.centres[0].tolist() == [0.0, 0.0]
        assert placed.weights[0] == 3.0
        assert placed.widths[0] == 2.0
        check_placement_rule(scenario, obstacles, config.workspace, n_fixed=1)


def test_impossible_obstacles_raise_a_scenario_error(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config(
        "scenario=two_groups", "scenario.obstacles.count=50", "scenario.obstacles.gap=5"
    )
    with pytest.raises(ScenarioError, match=r"scenario\.obstacles"):
        build_scenario(config.scenario, 0)


# --- the generated layout ------------------------------------------------------------------------


def test_swarm_layout_builds_and_runs(compose_config: Callable[..., Config]) -> None:
    config = compose_config(
        "scenario=swarm", "scenario.layout.n_vehicles=50", "scenario.max_steps=5"
    )
    n_groups = config.scenario.layout.n_groups
    scenario = build_scenario(config.scenario, 0)
    ws = scenario.world.workspace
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

    tally, positions, _ = simulated(scenario, config.planner, 0)
    assert tally.steps == 5
    assert positions.shape == (6, 50, 2)
    assert np.all(np.isfinite(positions))
    assert np.all(ws.contains(positions))
    moved = np.linalg.norm(positions[-1] - positions[0], axis=1)
    assert np.all(moved > 0.0)


def test_placement_gives_up_when_its_time_is_up(
    compose_config: Callable[..., Config], monkeypatch: pytest.MonkeyPatch
) -> None:
    """An impossible count with a huge max_tries used to hang: placement stops after
    PLACEMENT_SECONDS whatever max_tries says, and says what to change."""
    monkeypatch.setattr("troop.core.scenario.PLACEMENT_SECONDS", 0.2)
    config = compose_config(
        "scenario.obstacles.count=60",
        "scenario.obstacles.gap=5",
        "scenario.obstacles.max_tries=1000000000",
    )
    with pytest.raises(ScenarioError, match=r"of 60 random obstacles in \d+ tries \(time is up\)"):
        build_scenario(config.scenario, 0)


def test_steps_and_contour_stay_below_the_workspace_size(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("scenario.step_range=[0.1,31]")
    with pytest.raises(ScenarioError, match=r"^scenario\.step_range: .* longest side 30"):
        build_scenario(config.scenario, 0)
    scenario = build_scenario(compose_config().scenario, 0)
    check_contour(scenario, Contour(np.zeros(3), 30.0))  # the longest side itself is allowed
    with pytest.raises(ScenarioError, match=r"^planner\.contour_radius: .* side 30, got 31"):
        check_contour(scenario, Contour(np.zeros(3), 31.0))


def test_a_generated_workspace_stays_within_the_coordinate_bound(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("scenario=swarm", "scenario.layout.spacing=1000000")
    with pytest.raises(ScenarioError, match=r"^scenario\.layout: .* beyond .* \+-1e\+06"):
        build_scenario(config.scenario, 0)
