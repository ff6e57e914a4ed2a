"""Typed configuration: the schema every Hydra config and override is checked against.

Plain dataclasses (no Hydra import here); `troop.app.configs` registers them in Hydra's
ConfigStore. The values live once, in the YAML files of `conf/`; the dataclasses hold the types,
a comment per key, and the rules on values (`troop.config.rules`), checked after composition.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from troop.config.rules import (
    SEED_LIMIT,
    at_least,
    at_most,
    counted,
    each,
    gaussian_width,
    nonnegative,
    one_of,
    optional,
    ordered_range,
    point,
    positive,
    positive_low,
    rules,
    safe_name,
    width_range,
)
from troop.errors import ConfigError

LOG_SECONDS = 1e9  # max_steps * dt: the log's clock (ns after 2000-01-01) stays inside int64
MAX_TRIES = 10**9  # obstacle placement draws (a time budget also stops it: troop.core.scenario)
MAX_SIDES = 1024  # vertices of each obstacle polygon (planner=orca)
MAX_PASSES = 1000  # safe-distance passes per step (scenario.safe_passes)


class ObstacleCombine(Enum):
    sum = "sum"  # eq. (12): sum of the Gaussian peaks (the paper)
    max = "max"  # the largest peak (Passino)


class GoalCost(Enum):
    distance = "distance"  # Euclidean distance to the goal (the paper)
    squared = "squared"  # squared distance (Passino)


class Precision(Enum):
    float64 = "float64"  # the goal and obstacle terms and the sum in double precision (exact)
    float32 = "float32"  # in single precision: faster, each entry within 2^-21 of float64's


class PerturbationSide(Enum):
    one_sided = "one_sided"  # dl = f*lambda*U, dtheta = 2*pi*U (the paper's pseudo-code)
    symmetric = "symmetric"  # dl = f*lambda*(2U-1), dtheta = 2*pi*(2U-1) (Passino)


class ObstacleMotion(Enum):
    static = "static"  # obstacles never move (the paper)
    constant_velocity = "constant_velocity"  # a speed ~ U[speed_range] and heading each, kept
    random_walk = "random_walk"  # every step a new heading and a speed ~ U[speed_range]


class SensingMemory(Enum):
    none = "none"  # plan with the obstacles in range now (eq. 13's M_l alone)
    own = "own"  # everything this vehicle has sensed so far
    shared = "shared"  # everything any vehicle has sensed so far (the paper's common map)


class ClampAt(Enum):
    start = "start"  # clip the position into the workspace before planning (Passino)
    end = "end"  # clip after motion, perturbation and the safe-distance shift


@dataclass
class PerturbationConfig:
    enabled: bool  # the artificial perturbation of Steps 13-14
    fraction: float = field(metadata=rules(nonnegative))  # largest length, x the vehicle's step
    side: PerturbationSide


class EscapeStrategy(Enum):
    none = "none"  # no escape: the planner alone
    virtual_obstacle = "virtual_obstacle"  # a repulsive peak at the stuck point (Park & Lee 2003)
    random_walk = "random_walk"  # a bounded random walk (Barraquand & Latombe 1991)


@dataclass
class EscapeConfig:
    """Escape from local minima (`planner/escape` group; troop.core.escape): a vehicle is stuck
    when its goal distance fell by less than `min_progress` over the last `window` steps."""

    strategy: EscapeStrategy
    window: int = field(metadata=rules(at_least(1), counted))  # W: steps of the stuck test
    min_progress: float = field(metadata=rules(nonnegative))  # distance it must gain over W
    goal_zone: float = field(metadata=rules(nonnegative))  # never stuck this near its goal
    # (nor once arrived)
    obstacle_weight: float = field(metadata=rules(positive))  # virtual_obstacle: its peak's c
    obstacle_width: float = field(metadata=rules(gaussian_width))  # virtual_obstacle: its v
    walk_steps: int = field(metadata=rules(at_least(1), counted))  # random_walk: L steps
    max_turn: float = field(metadata=rules(nonnegative, at_most(math.pi)))  # random_walk:
    # radians each step may turn from the last


@dataclass
class PlannerConfig:
    """What every planner has: the `planner` group's options each extend it with their own keys
    (and `troop.core.planners` maps each schema to its implementation)."""

    escape: EscapeConfig  # from local minima (`planner/escape`: none, virtual_obstacle, ...)


@dataclass
class SampledPlannerConfig(PlannerConfig):
    """What the planners that score a sampled contour share (Section 4.1, Steps 1-5)."""

    n_directions: int = field(metadata=rules(at_least(3), counted))  # N: points, theta_m = m*2*pi/N
    contour_radius: float = field(metadata=rules(positive))  # r: radius of the sampled contour
    w_obstacle: float = field(metadata=rules(nonnegative))  # w1
    obstacle_combine: ObstacleCombine  # sum (eq. 12) or max (Passino; the pseudo-code's "the
    # furthest obstacle distance" read literally) of the peaks
    obstacle_cutoff: float | None = field(metadata=rules(optional(positive)))  # drop obstacles
    # farther than r + this many v_i (null: never)
    w_goal: float = field(metadata=rules(nonnegative))  # w2
    goal_cost: GoalCost


@dataclass
class ContourPlannerConfig(SampledPlannerConfig):
    """The sampled-contour planner of Sanyal et al. (2012) (Section 4.1) and Passino."""

    w_neighbour: float = field(metadata=rules(nonnegative))  # other vehicles' peaks (0: off)
    neighbour_width: float = field(metadata=rules(gaussian_width))  # width of a neighbour's peak
    neighbour_cutoff: float = field(metadata=rules(positive))  # peaks beyond this many widths
    # are dropped (< exp(-cutoff^2))
    perturbation: PerturbationConfig
    precision: Precision  # of the goal and obstacle terms and the sum (the neighbour term is
    # float32 either way); float32 changes trajectories in the last bits


@dataclass
class LiteralPlannerConfig(SampledPlannerConfig):
    """The paper's pseudo-code read as written (Section 4.1, Steps 1-16): obstacle and goal terms
    only, Step 10 on consecutive pairs, clamping at the start of each step."""

    shift: float = field(metadata=rules(positive))  # Step 10: x_i moves this far along one axis
    perturbation: PerturbationConfig


@dataclass
class KhatibPlannerConfig(PlannerConfig):
    """Khatib's (1986) potential field, descended lambda_i per step (`planner=khatib`)."""

    k_att: float = field(metadata=rules(positive))  # attractive gain
    switch_distance: float = field(metadata=rules(positive))  # d*: quadratic within, conic beyond
    eta: float = field(metadata=rules(nonnegative))  # FIRAS gain of the obstacles (0: off)
    rho_0: float = field(metadata=rules(positive))  # influence distance from an obstacle's disc
    core: float = field(metadata=rules(nonnegative))  # an obstacle's disc radius, x its width v_i
    # (1: the scenario's default core_radius)
    eta_neighbour: float = field(metadata=rules(nonnegative))  # FIRAS gain of other vehicles
    rho_0_neighbour: float = field(metadata=rules(positive))  # influence distance from their disc
    vehicle_clearance: float = field(metadata=rules(nonnegative))  # radius of another vehicle's
    # disc (its predicted centre; 2 x vehicle_radius: contact at its edge)
    goal_power: float = field(metadata=rules(nonnegative, at_most(4.0)))  # n: the obstacles'
    # repulsion x ||x - g||^n (Ge & Cui 2000: goals non-reachable with obstacles nearby; 0: off)
    perturbation: PerturbationConfig


@dataclass
class OrcaPlannerConfig(PlannerConfig):
    """ORCA (van den Berg et al. 2011) toward the goal, through RVO2 (`pyrvo`): each vehicle's
    preferred velocity points at its goal at lambda_i / dt, its speed at most lambda_i / dt.
    Times in seconds, distances in workspace units (RVO2's examples' defaults)."""

    radius: float = field(metadata=rules(positive))  # agent radius: ORCA keeps two centres
    # 2 radius apart (0.4: the scenarios' safe_distance 0.8)
    neighbour_distance: float = field(metadata=rules(positive))  # other vehicles considered
    # within this distance
    max_neighbours: int = field(metadata=rules(at_least(1), counted))  # the nearest this many
    time_horizon: float = field(metadata=rules(positive))  # tau: velocities safe from other
    # vehicles for this long
    time_horizon_obstacles: float = field(metadata=rules(positive))  # the same for obstacles
    core: float = field(metadata=rules(positive))  # an obstacle's disc radius, x its width v_i
    # (1: the scenario's default core_radius)
    obstacle_sides: int = field(metadata=rules(at_least(3), at_most(MAX_SIDES)))  # the
    # polygon circumscribing each disc, as RVO2 takes obstacles
    perturbation: PerturbationConfig


@dataclass
class BoxConfig:
    lower: list[float] = field(metadata=rules(point))  # [xmin, ymin] (3-D: and zmin)
    upper: list[float] = field(metadata=rules(point))  # [xmax, ymax] (3-D: and zmax)

    def check(self, key: str) -> None:
        if len(self.lower) != len(self.upper):
            expected = f"as many coordinates as {key}.lower={list(self.lower)}"
            raise ConfigError(f"{key}.upper", expected, self.upper)
        if not all(lo < hi for lo, hi in zip(self.lower, self.upper, strict=True)):
            raise ConfigError(f"{key}.upper", f"above {key}.lower={list(self.lower)}", self.upper)


@dataclass
class ObstacleSpec:
    centre: list[float] = field(metadata=rules(point))  # x_s^i
    weight: float = field(metadata=rules(positive))  # c_i
    width: float = field(metadata=rules(gaussian_width))  # v_i


@dataclass
class ObstaclesConfig:
    count: int = field(metadata=rules(at_least(0), counted))  # random obstacles (besides `fixed`)
    weight_range: list[float] = field(metadata=rules(positive_low))  # c_i ~ U[lo, hi]
    width_range: list[float] = field(metadata=rules(width_range))  # v_i ~ U[lo, hi]
    gap: float | None = field(metadata=rules(optional(nonnegative)))  # centres >= v_i + v_j
    # + gap apart (null: no rule between obstacles, they may overlap)
    clearance: float = field(metadata=rules(nonnegative))  # starts/goals >= core + this
    region: BoxConfig | None  # where random centres may fall (null: the workspace)
    fixed: list[ObstacleSpec]  # hand-placed obstacles
    max_tries: int = field(metadata=rules(at_least(1), at_most(MAX_TRIES)))  # draws
    motion: ObstacleMotion  # static, or moving (reflected at the workspace bounds)
    speed_range: list[float] = field(metadata=rules(ordered_range()))  # distance per step
    # ~ U[lo, hi], drawn per obstacle (constant_velocity) or per obstacle and step (random_walk)


class LayoutKind(Enum):
    shuffled = "shuffled"  # starts anywhere along the bottom, goal areas side by side on top
    crossing = "crossing"  # each group starts in a column and parks in its neighbour's
    # (troop.core.crossing: the flows cross; goal slots dealt by expected arrival)


@dataclass
class LayoutConfig:
    """Starts and goals generated from the seed (for large troops)."""

    n_vehicles: int = field(metadata=rules(at_least(0), counted))  # 0: listed instead
    n_groups: int  # goal areas along the top edge; vehicle i belongs to group i % n_groups
    spacing: float  # distance between neighbouring start slots and goal slots
    kind: LayoutKind  # shuffled (scenario=swarm) or crossing (=crowd)
    goal_spacing: float | None  # crossing: between goal slots (null: spacing)

    def check(self, key: str) -> None:
        if self.n_vehicles == 0:
            return
        at_least(1)(self.n_groups, f"{key}.n_groups")
        if self.n_groups > self.n_vehicles:
            raise ConfigError(f"{key}.n_groups", f"<= n_vehicles={self.n_vehicles}", self.n_groups)
        positive(self.spacing, f"{key}.spacing")
        optional(positive)(self.goal_spacing, f"{key}.goal_spacing")
        if self.goal_spacing is not None and self.kind is not LayoutKind.crossing:
            raise ConfigError(f"{key}.goal_spacing", "null unless kind=crossing", self.goal_spacing)


@dataclass
class ScenarioConfig:
    name: str = field(metadata=rules(safe_name))  # names the run's folder: outputs/runs/NAME/
    dimensions: int = field(metadata=rules(one_of(2, 3)))  # D: 2, the plane; 3, aerial
    # troops (points [x, y, z], the contour on a sphere, obstacles balls; troop.core.space)
    workspace: BoxConfig | None  # null only with a generated layout (sized to fit)
    # Points are list[list[Any]]: OmegaConf 2.3 refuses whole numbers when merging into
    # list[list[float]]; the rules check that each point is `dimensions` numbers.
    starts: list[list[Any]] = field(metadata=rules(each(point)))  # [[x, y], ...] per vehicle
    goals: list[list[Any]] = field(metadata=rules(each(point)))  # [[x, y], ...] per goal
    vehicle_goal: list[int]  # goal index of each vehicle
    layout: LayoutConfig  # n_vehicles > 0: generate starts and goals instead
    step_range: list[float] = field(metadata=rules(ordered_range(positive_high=True)))
    # lambda_i ~ U[lo, hi]
    vehicle_radius: float = field(metadata=rules(nonnegative))  # two touch below 2 radii
    safe_distance: float = field(metadata=rules(nonnegative))  # Step 10: closer pairs shift
    goal_tolerance: float | None = field(metadata=rules(optional(positive)))  # arrived within
    # this distance (null: never stop)
    core_radius: float = field(metadata=rules(nonnegative))  # core: distance < this * v_i
    max_steps: int | None = field(metadata=rules(optional(at_least(1)), optional(counted)))
    # null: derived, ceil(2 * the longest start-to-goal distance / step_range[0])
    # (troop.core.scenario.derived_max_steps)
    dt: float = field(metadata=rules(positive))  # sample time T: log time of step k is k*dt
    clamp_at: ClampAt
    obstacles: ObstaclesConfig
    safe_passes: int = field(metadata=rules(at_least(1), at_most(MAX_PASSES)))
    # Step 10's shift repeated until no pair is closer than safe_distance, at most this many
    # times (1: the paper's single pass; troop.core.planners.crowding)
    core_guard: bool  # every pass of the shift ends by moving the vehicles it left inside an
    # obstacle's core out to the core's edge (static obstacles; troop.core.planners.crowding)

    def check(self, key: str) -> None:
        """A listed troop needs a workspace, starts, goals and a goal per start; a generated
        layout lists none of them; the log's clock holds max_steps * dt; the core guard
        needs static obstacles."""
        if self.core_guard and self.obstacles.motion is not ObstacleMotion.static:
            raise ConfigError(
                f"{key}.core_guard",
                "false with moving obstacles (the guard keeps vehicles out of static cores)",
                True,
            )
        if self.max_steps is None and not self.step_range[0] > 0:
            raise ConfigError(
                f"{key}.max_steps",
                f"a number of steps, or null with step_range[0] > 0 (got {list(self.step_range)})",
                None,
            )
        if self.max_steps is not None and self.max_steps * self.dt > LOG_SECONDS:
            raise ConfigError(
                f"{key}.max_steps",
                f"max_steps * dt <= {LOG_SECONDS:g} s (dt={self.dt}: the log's clock)",
                self.max_steps,
            )
        self.check_dimensions(key)
        if self.layout.n_vehicles > 0:
            if self.starts or self.goals or self.vehicle_goal:
                raise ConfigError(
                    f"{key}.layout.n_vehicles",
                    "0 when starts/goals are listed (a generated layout is scenario=swarm)",
                    self.layout.n_vehicles,
                )
            return
        if self.workspace is None:
            raise ConfigError(f"{key}.workspace", "a box {lower, upper} (or a layout)", None)
        if not self.starts:
            raise ConfigError(f"{key}.starts", "at least one start [x, y]", [])
        if not self.goals:
            raise ConfigError(f"{key}.goals", "at least one goal [x, y]", [])
        if len(self.vehicle_goal) != len(self.starts):
            raise ConfigError(
                f"{key}.vehicle_goal",
                f"one goal index per start ({len(self.starts)})",
                list(self.vehicle_goal),
            )
        for i, goal in enumerate(self.vehicle_goal):
            if not 0 <= goal < len(self.goals):
                raise ConfigError(
                    f"{key}.vehicle_goal[{i}]", f"a goal index in 0..{len(self.goals) - 1}", goal
                )

    def check_dimensions(self, key: str) -> None:
        """Every listed point has `dimensions` coordinates; generated layouts are 2-D only."""
        d = self.dimensions
        if d != 2 and self.layout.n_vehicles > 0:
            raise ConfigError(
                f"{key}.layout.n_vehicles",
                "0 in 3-D (generated layouts are 2-D only)",
                self.layout.n_vehicles,
            )
        points: list[tuple[str, list[Any]]] = []
        for name, box in (
            ("workspace", self.workspace),
            ("obstacles.region", self.obstacles.region),
        ):
            if box is not None:
                points += [(f"{name}.lower", box.lower), (f"{name}.upper", box.upper)]
        points += [(f"starts[{i}]", p) for i, p in enumerate(self.starts)]
        points += [(f"goals[{i}]", p) for i, p in enumerate(self.goals)]
        fixed = enumerate(self.obstacles.fixed)
        points += [(f"obstacles.fixed[{i}].centre", o.centre) for i, o in fixed]
        for name, values in points:
            if len(values) != d:
                shape = "[x, y]" if d == 2 else "[x, y, z]"
                raise ConfigError(
                    f"{key}.{name}", f"a point {shape} (scenario.dimensions={d})", list(values)
                )


@dataclass
class SensingConfig:
    """What each vehicle knows of the world (`sensing` group; `full` is exact, total knowledge)."""

    range: float | None = field(metadata=rules(optional(positive)))  # an obstacle is sensed
    # when its centre is within this distance (null: every obstacle, always)
    memory: SensingMemory  # which sightings a vehicle plans with
    neighbour_range: float | None = field(metadata=rules(optional(positive)))  # other vehicles
    # are seen within this distance (null: all)
    position_noise: float = field(metadata=rules(nonnegative))  # sigma of each sighting's centre
    widening: float = field(metadata=rules(nonnegative))  # k in v' = sqrt(v^2 + k sigma_est^2)

    @property
    def full(self) -> bool:
        """Exact, total knowledge: every vehicle sees every obstacle and vehicle, as before."""
        return knows_everything(self.range, self.neighbour_range, self.position_noise)


class CostSelection(Enum):
    all = "all"  # every vehicle's cost vectors
    first = "first"  # vehicles 0..first-1
    listed = "listed"  # the vehicles in `listed`


class Viewer(Enum):
    none = "none"  # no live viewer
    spawn = "spawn"  # start a Rerun viewer and stream to it
    connect = "connect"  # stream to a viewer already running at `viewer_url`


@dataclass
class CostsConfig:
    """Whose cost vectors the recordings hold (poses are always recorded for every vehicle)."""

    vehicles: CostSelection
    first: int = field(metadata=rules(at_least(0)))  # with vehicles=first: vehicles 0..first-1
    listed: list[int] = field(metadata=rules(each(at_least(0))))  # with vehicles=listed


@dataclass
class RecordConfig:
    mcap: bool  # write run.mcap (the source of truth for the pipelines)
    rrd: bool  # write run.rrd (the Rerun recording)
    metrics: bool  # run the metrics stage on run.mcap at the end (needs mcap)
    costs: CostsConfig
    map_cells: int = field(metadata=rules(at_least(2), at_most(4000)))  # map cells per side
    block_steps: int = field(metadata=rules(at_least(1), counted))  # .rrd columns of steps
    every: int | None = field(metadata=rules(optional(at_least(1)), optional(counted)))  # .rrd:
    # vehicles' poses at every k-th step (null: derived from the troop's size, `rerun.scale`)
    viewer: Viewer  # also stream the Rerun recording to a live viewer
    viewer_url: str  # for viewer=connect


@dataclass
class Config:
    seed: int = field(metadata=rules(at_least(0), at_most(SEED_LIMIT)))  # every stream
    scenario: ScenarioConfig
    planner: PlannerConfig  # one of the `planner` group's schemas (ContourPlannerConfig, ...)
    record: RecordConfig
    sensing: SensingConfig

    def check(self, key: str) -> None:
        check_space(self)


SAMPLING_PLANNERS = ("paper", "passino", "paper_literal")  # the planners that work in 3-D


def check_space(config: Config) -> None:
    """What works in 3-D: the sampling planners (khatib and orca are 2-D only), escape none or
    virtual_obstacle (random_walk turns angles: 2-D only) and full sensing (the log's
    estimates are 2-D: range-limited sensing is 2-D only)."""
    if config.scenario.dimensions == 2:
        return
    planner = config.planner
    if not isinstance(planner, SampledPlannerConfig):
        option = type(planner).__name__.removesuffix("PlannerConfig").lower()  # khatib, orca
        raise ConfigError(
            "planner",
            f"a sampling planner in 3-D ({', '.join(SAMPLING_PLANNERS)} or their tuned "
            f"variants; planner={option} is 2-D only)",
            option,
        )
    if planner.escape.strategy is EscapeStrategy.random_walk:
        raise ConfigError(
            "planner.escape.strategy",
            "none or virtual_obstacle in 3-D (random_walk is 2-D only)",
            planner.escape.strategy.value,
        )
    sensing = config.sensing
    if not sensing.full:
        raise ConfigError(
            "sensing",
            "sensing=full in 3-D (range-limited or noisy sensing is 2-D only)",
            f"range={sensing.range}, neighbour_range={sensing.neighbour_range}, "
            f"position_noise={sensing.position_noise}",
        )


def without_options_off(resolved: dict[str, Any]) -> dict[str, Any]:
    """The resolved config as logged and digested: options added after the first logs are left
    out while they are off (`OPTIONS_OFF`), so that a run that does not use them keeps its bytes
    (run.mcap, digests, recording ids). Key order is kept."""
    logged = dict(resolved)
    for path, keys, off in OPTIONS_OFF:
        logged = dropped(logged, path, keys, off)
    return logged


def dropped(
    tree: dict[str, Any],
    path: tuple[str, ...],
    keys: tuple[str, ...],
    off: Callable[[dict[str, Any]], bool],
) -> dict[str, Any]:
    """`tree` with `keys` left out of its section at `path` when `off(section)` (copied along
    the path only; a missing section: `tree` as it is)."""
    if path:
        section = tree.get(path[0])
        if not isinstance(section, dict):
            return tree
        return {**tree, path[0]: dropped(section, path[1:], keys, off)}
    return {k: v for k, v in tree.items() if k not in keys} if off(tree) else tree


def escape_off(escape: Any) -> bool:
    """The planner's `escape` is strategy none (or not there)."""
    return not isinstance(escape, dict) or escape.get("strategy") == EscapeStrategy.none.value


def knows_everything(range: Any, neighbour_range: Any, position_noise: Any) -> bool:
    """Sensing is full: no range on obstacles or on neighbours, no noise."""
    return range is None and neighbour_range is None and position_noise == 0


def full_sensing(sensing: Any) -> bool:
    """A logged `sensing` section at full knowledge (`knows_everything`)."""
    return isinstance(sensing, dict) and knows_everything(
        sensing.get("range"), sensing.get("neighbour_range"), sensing.get("position_noise")
    )


# Options added after the first logs: (the section's path, the keys left out, when they are off).
OPTIONS_OFF: list[tuple[tuple[str, ...], tuple[str, ...], Callable[[dict[str, Any]], bool]]] = [
    (("planner",), ("escape",), lambda planner: escape_off(planner.get("escape"))),
    (("planner",), ("precision",), lambda p: p.get("precision") == Precision.float64.value),
    (("record",), ("every",), lambda record: record.get("every") is None),  # derived
    ((), ("sensing",), lambda config: full_sensing(config.get("sensing"))),
    (
        ("scenario", "obstacles"),
        ("motion", "speed_range"),
        lambda obstacles: obstacles.get("motion") == ObstacleMotion.static.value,
    ),
    (("scenario",), ("safe_passes",), lambda scenario: scenario.get("safe_passes") == 1),
    (("scenario",), ("dimensions",), lambda scenario: scenario.get("dimensions") == 2),
    (("scenario",), ("core_guard",), lambda scenario: scenario.get("core_guard") is False),
    (
        ("scenario", "layout"),
        ("kind", "goal_spacing"),
        lambda layout: layout.get("kind") == LayoutKind.shuffled.value,
    ),
]
