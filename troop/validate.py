"""Value checks after composition: types are Hydra's job, ranges and shapes are ours."""

from __future__ import annotations

import math
from collections.abc import Sequence

from troop.config import (
    BoxConfig,
    Config,
    ObstaclesConfig,
    PlannerConfig,
    RecordConfig,
    ScenarioConfig,
)
from troop.errors import ConfigError


def validate(config: Config) -> None:
    """Raise ConfigError naming the first key whose value is not allowed."""
    at_least(config.seed, 0, "seed")
    check_planner(config.planner)
    check_scenario(config.scenario)
    check_record(config.record)


def check_record(record: RecordConfig) -> None:
    at_least(record.costs.first, 0, "record.costs.first")
    for i, vehicle in enumerate(record.costs.listed):
        at_least(vehicle, 0, f"record.costs.listed[{i}]")
    at_least(record.map_cells, 2, "record.map_cells")
    at_most(record.map_cells, 4000, "record.map_cells")
    at_least(record.block_steps, 1, "record.block_steps")


def check_vehicle_indices(listed: Sequence[int], n_vehicles: int) -> None:
    """Listed cost vehicles must exist (known only once the scenario is built)."""
    for i, vehicle in enumerate(listed):
        if vehicle >= n_vehicles:
            raise ConfigError(
                f"record.costs.listed[{i}]", f"a vehicle index below {n_vehicles}", vehicle
            )


def at_least(value: float, low: float, key: str) -> None:
    if not (value >= low and math.isfinite(value)):
        raise ConfigError(key, f"a finite number >= {low}", value)


def positive(value: float, key: str) -> None:
    if not (value > 0 and math.isfinite(value)):
        raise ConfigError(key, "a finite number > 0", value)


def at_most(value: float, high: float, key: str) -> None:
    if not value <= high:
        raise ConfigError(key, f"<= {high}", value)


def ordered_range(values: Sequence[float], key: str, low: float = 0.0) -> None:
    finite = all(math.isfinite(v) for v in values)
    if len(values) != 2 or not finite or not low <= values[0] <= values[1]:
        raise ConfigError(key, f"[lo, hi] with {low} <= lo <= hi", list(values))


def point(values: Sequence[float], key: str) -> None:
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    if len(values) != 2 or not numbers or not all(math.isfinite(v) for v in values):
        raise ConfigError(key, "a point [x, y] of two finite numbers", list(values))


def check_box(config: BoxConfig, key: str) -> None:
    point(config.lower, f"{key}.lower")
    point(config.upper, f"{key}.upper")
    if not all(lo < hi for lo, hi in zip(config.lower, config.upper, strict=True)):
        raise ConfigError(
            f"{key}.upper", f"above {key}.lower={list(config.lower)}", list(config.upper)
        )


def check_planner(planner: PlannerConfig) -> None:
    at_least(planner.n_directions, 3, "planner.n_directions")
    positive(planner.contour_radius, "planner.contour_radius")
    at_least(planner.w_obstacle, 0.0, "planner.w_obstacle")
    at_least(planner.w_goal, 0.0, "planner.w_goal")
    at_least(planner.w_neighbour, 0.0, "planner.w_neighbour")
    positive(planner.neighbour_width, "planner.neighbour_width")
    positive(planner.neighbour_cutoff, "planner.neighbour_cutoff")
    if planner.obstacle_cutoff is not None:
        positive(planner.obstacle_cutoff, "planner.obstacle_cutoff")
    at_least(planner.perturbation.fraction, 0.0, "planner.perturbation.fraction")


def check_scenario(scenario: ScenarioConfig) -> None:
    at_least(scenario.layout.n_vehicles, 0, "scenario.layout.n_vehicles")
    if scenario.layout.n_vehicles == 0:
        check_listed_troop(scenario)
    else:
        if scenario.starts or scenario.goals or scenario.vehicle_goal:
            raise ConfigError(
                "scenario.layout.n_vehicles",
                "0 when starts/goals are listed (a generated layout is scenario=swarm)",
                scenario.layout.n_vehicles,
            )
        at_least(scenario.layout.n_groups, 1, "scenario.layout.n_groups")
        if scenario.layout.n_groups > scenario.layout.n_vehicles:
            raise ConfigError(
                "scenario.layout.n_groups",
                f"<= n_vehicles={scenario.layout.n_vehicles}",
                scenario.layout.n_groups,
            )
        positive(scenario.layout.spacing, "scenario.layout.spacing")
    ordered_range(scenario.step_range, "scenario.step_range")
    positive(scenario.step_range[1], "scenario.step_range[1]")
    at_least(scenario.vehicle_radius, 0.0, "scenario.vehicle_radius")
    at_least(scenario.safe_distance, 0.0, "scenario.safe_distance")
    if scenario.goal_tolerance is not None:
        positive(scenario.goal_tolerance, "scenario.goal_tolerance")
    at_least(scenario.core_radius, 0.0, "scenario.core_radius")
    at_least(scenario.max_steps, 1, "scenario.max_steps")
    positive(scenario.dt, "scenario.dt")
    check_obstacles(scenario.obstacles)


def check_listed_troop(scenario: ScenarioConfig) -> None:
    if scenario.workspace is None:
        raise ConfigError("scenario.workspace", "a box {lower, upper} (or a layout)", None)
    check_box(scenario.workspace, "scenario.workspace")
    if not scenario.starts:
        raise ConfigError("scenario.starts", "at least one start [x, y]", [])
    if not scenario.goals:
        raise ConfigError("scenario.goals", "at least one goal [x, y]", [])
    for i, start in enumerate(scenario.starts):
        point(start, f"scenario.starts[{i}]")
    for i, goal in enumerate(scenario.goals):
        point(goal, f"scenario.goals[{i}]")
    if len(scenario.vehicle_goal) != len(scenario.starts):
        raise ConfigError(
            "scenario.vehicle_goal",
            f"one goal index per start ({len(scenario.starts)})",
            list(scenario.vehicle_goal),
        )
    for i, goal in enumerate(scenario.vehicle_goal):
        if not 0 <= goal < len(scenario.goals):
            raise ConfigError(
                f"scenario.vehicle_goal[{i}]", f"a goal index in 0..{len(scenario.goals) - 1}", goal
            )


def check_obstacles(obstacles: ObstaclesConfig) -> None:
    key = "scenario.obstacles"
    at_least(obstacles.count, 0, f"{key}.count")
    ordered_range(obstacles.weight_range, f"{key}.weight_range")
    positive(obstacles.weight_range[0], f"{key}.weight_range[0]")
    ordered_range(obstacles.width_range, f"{key}.width_range")
    positive(obstacles.width_range[0], f"{key}.width_range[0]")
    at_least(obstacles.gap, 0.0, f"{key}.gap")
    at_least(obstacles.clearance, 0.0, f"{key}.clearance")
    at_least(obstacles.max_tries, 1, f"{key}.max_tries")
    if obstacles.region is not None:
        check_box(obstacles.region, f"{key}.region")
    for i, spec in enumerate(obstacles.fixed):
        point(spec.centre, f"{key}.fixed[{i}].centre")
        positive(spec.weight, f"{key}.fixed[{i}].weight")
        positive(spec.width, f"{key}.fixed[{i}].width")
