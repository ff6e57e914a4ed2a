"""troop.config: the shipped configs compose into typed, checked Configs; the value rules name
the first key whose value is not allowed. (Bad input on the command line is an e2e test.)"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import pytest

from troop.config.rules import check_vehicle_indices, validate
from troop.config.schema import (
    ClampAt,
    Config,
    ContourPlannerConfig,
    GoalCost,
    ObstacleCombine,
    PerturbationSide,
)
from troop.errors import ConfigError


def test_the_planner_options_compose_into_their_schema(
    compose_config: Callable[..., Config],
) -> None:
    paper = compose_config().planner
    passino = compose_config("scenario=passino").planner  # the scenario picks its planner
    assert isinstance(paper, ContourPlannerConfig) and isinstance(passino, ContourPlannerConfig)
    assert (paper.obstacle_combine, paper.goal_cost) == (ObstacleCombine.sum, GoalCost.distance)
    assert (passino.obstacle_combine, passino.goal_cost) == (ObstacleCombine.max, GoalCost.squared)
    assert paper.perturbation.side is PerturbationSide.one_sided
    assert passino.perturbation.side is PerturbationSide.symmetric
    assert compose_config("scenario=passino").scenario.clamp_at is ClampAt.start


def test_a_scenario_picks_a_planner_that_the_command_line_overrides(
    compose_config: Callable[..., Config],
) -> None:
    moving = compose_config("scenario=moving").planner  # planner=paper_moving: w1 = 2
    assert isinstance(moving, ContourPlannerConfig) and moving.w_obstacle == 2.0
    assert compose_config("scenario=moving", "planner=paper").planner.w_obstacle == 1.0
    khatib = compose_config("scenario=moving", "planner=khatib").planner
    assert type(khatib).__name__ == "KhatibPlannerConfig"


def test_validate_names_the_first_key_out_of_range(compose_config: Callable[..., Config]) -> None:
    config = compose_config()
    validate(config)  # the shipped config is fine
    planner = replace(config.planner, n_directions=2, contour_radius=-1.0)
    with pytest.raises(ConfigError, match=r"^planner\.n_directions: expected a finite number >= 3"):
        validate(replace(config, planner=planner))
    scenario = replace(config.scenario, vehicle_goal=[0, 0, 1, 2])
    with pytest.raises(ConfigError, match=r"^scenario\.vehicle_goal\[3\]: .* 0\.\.1, got 2"):
        validate(replace(config, scenario=scenario))


def test_listed_cost_vehicles_must_exist() -> None:
    check_vehicle_indices([0, 3], 4)
    with pytest.raises(ConfigError, match=r"record\.costs\.listed\[1\]: .* below 4, got 4"):
        check_vehicle_indices([1, 4], 4)
