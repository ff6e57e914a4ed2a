"""A `Scenario` (everything fixed for a run) and how it is built from its config and the seed:
layout, random obstacles, random speeds."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from troop.config.rules import COUNT_LIMIT, LIMIT
from troop.config.schema import (
    LOG_SECONDS,
    BoxConfig,
    ClampAt,
    LayoutConfig,
    LayoutKind,
    ObstacleMotion,
    ObstaclesConfig,
    ScenarioConfig,
)
from troop.core.crossing import Blocks, blocks, crossing_band, crossing_layout
from troop.core.motion import ObstacleTrack
from troop.core.planners.base import Contour
from troop.core.seeding import stream
from troop.core.world import Obstacles, Workspace, World
from troop.errors import ScenarioError


@dataclass(frozen=True)
class Scenario:
    """Everything fixed for a run: the world and the troop's starts, goals and steps."""

    name: str
    world: World
    goals: np.ndarray  # (g, D) goal points
    starts: np.ndarray  # (m, D)
    targets: np.ndarray  # (m, D) each vehicle's own goal point
    vehicle_goal: np.ndarray  # (m,) goal index
    vehicle_group: np.ndarray  # (m,) group index
    steps: np.ndarray  # (m,) lambda_i
    vehicle_radius: float
    safe_distance: float
    goal_tolerance: float | None  # None: no goal stop
    core_radius: float  # in widths v_i
    max_steps: int
    dt: float
    clamp_at: ClampAt
    safe_passes: int = (
        1  # Step 10's shift at most this many times a step (troop.core.planners.crowding)
    )
    core_guard: bool = False  # Step 10's shift leaves no vehicle in a core (crowding)

    @property
    def n_vehicles(self) -> int:
        return len(self.starts)

    @property
    def dims(self) -> int:
        """D: 2 in the plane, 3 for aerial troops (`scenario.dimensions`)."""
        return self.starts.shape[1]


def build_scenario(config: ScenarioConfig, seed: int) -> Scenario:
    """The scenario for `seed`. Raises ScenarioError when it cannot be built."""
    low, high = config.step_range
    m = config.layout.n_vehicles or len(config.starts)
    steps = stream(seed, "speeds").uniform(low, high, size=m)
    if config.layout.kind is LayoutKind.crossing and config.layout.n_vehicles > 0:
        check_extent(blocks(config.layout))
        workspace, starts, goals, vehicle_goal, targets = crossing_layout(
            config.layout, steps, stream(seed, "layout")
        )
    elif config.layout.n_vehicles > 0:
        workspace, starts, goals, vehicle_goal, targets = generated_layout(
            config.layout, stream(seed, "layout")
        )
    else:
        assert config.workspace is not None  # the config's rules require one without a layout
        workspace = box(config.workspace)
        starts = np.asarray(config.starts, dtype=float).reshape(-1, config.dimensions)
        goals = np.asarray(config.goals, dtype=float).reshape(-1, config.dimensions)
        vehicle_goal = np.asarray(config.vehicle_goal, dtype=np.intp)
        targets = goals[vehicle_goal]
    check_steps(workspace, list(config.step_range))
    check_inside(workspace, starts, "scenario.starts")
    check_inside(workspace, goals, "scenario.goals")
    region = obstacle_region(config, workspace)
    if not workspace.contains(np.stack([region.lower, region.upper])).all():
        raise ScenarioError(
            f"scenario.obstacles.region: expected a box inside the workspace "
            f"{workspace.lower.tolist()}..{workspace.upper.tolist()}, got "
            f"{region.lower.tolist()}..{region.upper.tolist()}"
        )
    obstacles = place_obstacles(
        config.obstacles,
        region,
        np.concatenate([starts, goals, targets]),
        config.core_radius,
        stream(seed, "obstacles"),
    )
    max_steps = config.max_steps
    if max_steps is None:
        max_steps = derived_max_steps(starts, targets, low)
        check_derived(max_steps, config.dt)
    return Scenario(
        name=config.name,
        world=World(workspace, obstacles, track(config.obstacles, workspace, obstacles, seed)),
        goals=goals,
        starts=starts,
        targets=targets,
        vehicle_goal=vehicle_goal,
        vehicle_group=vehicle_goal.copy(),
        steps=steps,
        vehicle_radius=config.vehicle_radius,
        safe_distance=config.safe_distance,
        goal_tolerance=config.goal_tolerance,
        core_radius=config.core_radius,
        max_steps=max_steps,
        dt=config.dt,
        clamp_at=config.clamp_at,
        safe_passes=config.safe_passes,
        core_guard=config.core_guard,
    )


SLACK = 2.0  # derived max_steps: this many times the slowest vehicle's time on the longest line


def derived_max_steps(starts: np.ndarray, targets: np.ndarray, slowest: float) -> int:
    """(m, D) starts and targets, the smallest step lambda_lo -> ceil(SLACK * D / lambda_lo),
    D the longest start-to-target distance (at least 1 step)."""
    longest = float(np.max(np.linalg.norm(targets - starts, axis=1)))
    return max(1, math.ceil(SLACK * longest / slowest))


def check_derived(max_steps: int, dt: float) -> None:
    """A derived max_steps fits the log's step indices and clock, as a given one must."""
    if max_steps > COUNT_LIMIT or max_steps * dt > LOG_SECONDS:
        raise ScenarioError(
            f"scenario.max_steps: derived {max_steps} steps, beyond the log's {COUNT_LIMIT} steps "
            f"or {LOG_SECONDS:g} s (dt={dt}); expected a larger step_range[0] or a max_steps"
        )


def max_steps_bound(config: ScenarioConfig) -> int:
    """An upper bound on the scenario's max_steps from its config alone (no arrays: the memory
    budget reads it before the scenario is built): max_steps when given, else the derivation
    over the workspace's diagonal (the crossing layout's: troop.core.crossing.blocks)."""
    if config.max_steps is not None:
        return config.max_steps
    if config.layout.n_vehicles > 0 and config.layout.kind is LayoutKind.crossing:
        check_extent(blocks(config.layout))  # first: the bound of a layout beyond it is moot
        longest = blocks(config.layout).longest()
    elif config.layout.n_vehicles > 0:
        longest = math.hypot(*shuffled_extent(config.layout))
    else:
        assert config.workspace is not None  # the config's rules require one without a layout
        longest = math.dist(config.workspace.lower, config.workspace.upper)
    return max(1, math.ceil(SLACK * longest / config.step_range[0]))


def check_extent(b: Blocks) -> None:
    """The crossing layout's workspace stays within troop's bound on coordinates."""
    reach = max(b.width, b.height) / 2
    if reach > LIMIT:
        raise ScenarioError(
            f"scenario.layout: the generated workspace reaches +-{reach:g}, beyond troop's "
            f"bound on coordinates +-{LIMIT:g}; expected fewer vehicles or a smaller spacing"
        )


def obstacle_region(config: ScenarioConfig, workspace: Workspace) -> Workspace:
    """Where random obstacles fall: obstacles.region, else the crossing layout's crossing band,
    else the workspace."""
    if config.obstacles.region is not None:
        return box(config.obstacles.region)
    if config.layout.n_vehicles > 0 and config.layout.kind is LayoutKind.crossing:
        return crossing_band(blocks(config.layout))
    return workspace


def track(
    config: ObstaclesConfig, workspace: Workspace, obstacles: Obstacles, seed: int
) -> ObstacleTrack | None:
    """The moving obstacles' track (None when they are static); they start inside."""
    if config.motion is ObstacleMotion.static:
        return None
    check_inside(workspace, obstacles.centres, "scenario.obstacles.fixed")
    return ObstacleTrack(
        config.motion,
        workspace.lower,
        workspace.upper,
        list(config.speed_range),
        stream(seed, "obstacle_motion"),
        [obstacles.centres],
    )


PLACEMENT_SECONDS = 10.0  # obstacle placement gives up after this long, whatever max_tries


def workspace_size(workspace: Workspace) -> float:
    """The workspace's longest side: no step or contour radius may exceed it."""
    return float(np.max(workspace.upper - workspace.lower))


def check_steps(workspace: Workspace, step_range: list[float]) -> None:
    if step_range[1] > workspace_size(workspace):
        raise ScenarioError(
            f"scenario.step_range: expected steps at most the workspace's longest side "
            f"{workspace_size(workspace):g}, got {step_range}"
        )


def check_contour(scenario: Scenario, contour: Contour | None) -> None:
    """The planner's contour radius (if it samples one) is at most the workspace's longest side."""
    side = workspace_size(scenario.world.workspace)
    if contour is not None and contour.radius > side:
        raise ScenarioError(
            f"planner.contour_radius: expected at most the workspace's longest side {side:g}, "
            f"got {contour.radius:g}"
        )


def box(config: BoxConfig) -> Workspace:
    return Workspace(np.asarray(config.lower, dtype=float), np.asarray(config.upper, dtype=float))


def check_inside(workspace: Workspace, points: np.ndarray, key: str) -> None:
    outside = np.flatnonzero(~workspace.contains(points))
    if len(outside):
        i = outside[0]
        raise ScenarioError(
            f"{key}[{i}]: expected a point inside the workspace "
            f"{workspace.lower.tolist()}..{workspace.upper.tolist()}, got {points[i].tolist()}"
        )


def place_obstacles(
    config: ObstaclesConfig,
    region: Workspace,
    keep_clear: np.ndarray,
    core_radius: float,
    rng: np.random.Generator,
) -> Obstacles:
    """The fixed obstacles plus `count` random ones, placed by rejection sampling.

    A random obstacle (centre, c, v) is accepted when every start and goal is at least
    core_radius * v + clearance from its centre and every obstacle already placed is at least
    v + v_j + gap away (clustered peaks make pockets where the potential field gets stuck; with
    gap None obstacles may overlap).
    """
    centres = [spec.centre for spec in config.fixed]
    weights = [spec.weight for spec in config.fixed]
    widths = [spec.width for spec in config.fixed]
    tries = 0
    deadline = time.monotonic() + PLACEMENT_SECONDS
    while len(weights) < len(config.fixed) + config.count:
        if tries == config.max_tries or (tries % 1024 == 0 and time.monotonic() > deadline):
            placed = len(weights) - len(config.fixed)
            spent = f"{tries} tries" + ("" if tries == config.max_tries else " (time is up)")
            raise ScenarioError(
                f"scenario.obstacles: placed only {placed} of {config.count} random obstacles "
                f"in {spent}; expected room for them in the region "
                f"{region.lower.tolist()}..{region.upper.tolist()} with gap={config.gap}, "
                f"clearance={config.clearance}, width_range={list(config.width_range)} "
                "(fewer or narrower obstacles, a smaller gap or a larger workspace)"
            )
        tries += 1
        centre = rng.uniform(region.lower, region.upper)
        weight = rng.uniform(config.weight_range[0], config.weight_range[1])
        width = rng.uniform(config.width_range[0], config.width_range[1])
        if np.any(
            np.linalg.norm(keep_clear - centre, axis=1) < core_radius * width + config.clearance
        ):
            continue
        if centres and config.gap is not None:
            apart = np.linalg.norm(np.asarray(centres) - centre, axis=1)
            if np.any(apart < width + np.asarray(widths) + config.gap):
                continue
        centres.append(centre.tolist())
        weights.append(weight)
        widths.append(width)
    return Obstacles(
        np.asarray(centres, dtype=float).reshape(-1, region.lower.size),
        np.asarray(weights, dtype=float),
        np.asarray(widths, dtype=float),
    )


def shuffled_extent(layout: LayoutConfig) -> tuple[float, float]:
    """The square workspace's sides that `generated_layout` sizes for the troop."""
    m, g, s = layout.n_vehicles, layout.n_groups, layout.spacing
    group_cols = math.ceil(math.sqrt(math.ceil(m / g)))
    rows = math.ceil(m / (group_cols * g))
    band = max(rows, math.ceil(math.ceil(m / g) / group_cols)) * s
    side = max(group_cols * g * s, 3 * band + 4 * s)
    return side, side


def generated_layout(
    layout: LayoutConfig, rng: np.random.Generator
) -> tuple[Workspace, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A square workspace sized for the troop, start slots along the bottom, goal areas on top.

    Starts: a grid of slots `spacing` apart in the bottom third, shuffled among vehicles.
    Goals: `n_groups` areas side by side in the top third; vehicle i belongs to group
    i % n_groups and targets its own slot in that group's area. Returns
    (workspace, starts, goals (group centres), vehicle_goal, targets).
    """
    m, g, s = layout.n_vehicles, layout.n_groups, layout.spacing
    per_group = math.ceil(m / g)
    group_cols = math.ceil(math.sqrt(per_group))
    cols = group_cols * g
    rows = math.ceil(m / cols)
    group_rows = math.ceil(per_group / group_cols)
    side = shuffled_extent(layout)[0]
    if side / 2 > LIMIT:
        raise ScenarioError(
            f"scenario.layout: the generated workspace reaches +-{side / 2:g}, beyond troop's "
            f"bound on coordinates +-{LIMIT:g}; expected fewer vehicles or a smaller spacing"
        )
    lower = np.array([-side / 2, -side / 2])
    workspace = Workspace(lower, -lower)
    slot = (np.arange(cols) + 0.5) * (side / cols) - side / 2
    start_slots = np.stack(np.meshgrid(slot, lower[1] + s + np.arange(rows) * s), -1).reshape(-1, 2)
    starts = start_slots[rng.permutation(len(start_slots))[:m]]
    vehicle_goal = np.arange(m) % g
    rank = np.arange(m) // g  # place of the vehicle within its group
    area = side / g
    local_x = (np.arange(group_cols) - (group_cols - 1) / 2) * s
    local_y = -lower[1] - s - np.arange(group_rows) * s
    goal_slots = np.stack(np.meshgrid(local_x, local_y), -1).reshape(-1, 2)
    centres_x = lower[0] + (np.arange(g) + 0.5) * area
    goals = np.stack([centres_x, np.full(g, goal_slots[:, 1].mean())], axis=1)
    targets = goal_slots[rank] + np.stack([centres_x[vehicle_goal], np.zeros(m)], axis=1)
    return workspace, starts, goals, vehicle_goal, targets
