"""Typed configuration: the schema every Hydra config and override is checked against.

Plain dataclasses (no Hydra import here); `troop.run` registers them in Hydra's ConfigStore.
Types are checked by OmegaConf at composition; `validate` checks values and geometry after it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class ObstacleCombine(Enum):
    sum = "sum"  # eq. (12): sum of the Gaussian peaks (the paper)
    max = "max"  # the largest peak (Passino)


class GoalCost(Enum):
    distance = "distance"  # Euclidean distance to the goal (the paper)
    squared = "squared"  # squared distance (Passino)


class PerturbationSide(Enum):
    one_sided = "one_sided"  # dl = f*lambda*U, dtheta = 2*pi*U (the paper's pseudo-code)
    symmetric = "symmetric"  # dl = f*lambda*(2U-1), dtheta = 2*pi*(2U-1) (Passino)


class ClampAt(Enum):
    start = "start"  # clip the position into the workspace before planning (Passino)
    end = "end"  # clip after motion, perturbation and the safe-distance shift


@dataclass
class PerturbationConfig:
    enabled: bool = True  # the artificial perturbation of Steps 13-14
    fraction: float = 0.1  # largest perturbation length, as a fraction of the vehicle's step
    side: PerturbationSide = PerturbationSide.one_sided


@dataclass
class PlannerConfig:
    n_directions: int = 72  # N: contour points, theta_m = m*2*pi/N
    contour_radius: float = 1.0  # r: radius of the sampled contour
    w_obstacle: float = 1.0  # w1
    obstacle_combine: ObstacleCombine = ObstacleCombine.sum
    obstacle_cutoff: float | None = 4.0  # drop obstacles beyond r + this many v_i (null: never)
    w_goal: float = 1.0  # w2
    goal_cost: GoalCost = GoalCost.distance
    w_neighbour: float = 1.0  # weight of the other vehicles' peaks (0 switches the term off)
    neighbour_width: float = 0.5  # width of a neighbour's Gaussian peak
    neighbour_cutoff: float = 4.0  # peaks farther than this many widths are dropped (< exp(-16))
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)


@dataclass
class BoxConfig:
    lower: list[float] = field(default_factory=lambda: [-15.0, -15.0])  # [xmin, ymin]
    upper: list[float] = field(default_factory=lambda: [15.0, 15.0])  # [xmax, ymax]


@dataclass
class ObstacleSpec:
    centre: list[float] = field(default_factory=lambda: [0.0, 0.0])  # x_s^i
    weight: float = 1.0  # c_i
    width: float = 1.0  # v_i


@dataclass
class ObstaclesConfig:
    count: int = 8  # random obstacles drawn from the seed (besides `fixed`)
    weight_range: list[float] = field(default_factory=lambda: [4.0, 8.0])  # c_i ~ U[lo, hi]
    width_range: list[float] = field(default_factory=lambda: [1.0, 2.5])  # v_i ~ U[lo, hi]
    gap: float = 2.0  # placement rule: centre distance >= v_i + v_j + gap
    clearance: float = 1.0  # placement rule: starts/goals >= core + clearance from a centre
    region: BoxConfig | None = None  # where random centres may fall (null: the workspace)
    fixed: list[ObstacleSpec] = field(default_factory=list)  # hand-placed obstacles
    max_tries: int = 20000  # rejection-sampling attempts before giving up


@dataclass
class LayoutConfig:
    """Starts and goals generated from the seed (for large troops)."""

    n_vehicles: int = 0  # 0: no generated layout (starts and goals are listed)
    n_groups: int = 4  # goal areas along the top edge; vehicle i belongs to group i % n_groups
    spacing: float = 2.0  # distance between neighbouring start slots and goal slots


@dataclass
class ScenarioConfig:
    name: str = "custom"
    workspace: BoxConfig | None = None  # null only with a generated layout (sized to fit)
    # Points are list[list[Any]]: OmegaConf 2.3 refuses whole numbers when merging into
    # list[list[float]]; `validate` checks that each point is two numbers.
    starts: list[list[Any]] = field(default_factory=list)  # [[x, y], ...] one per vehicle
    goals: list[list[Any]] = field(default_factory=list)  # [[x, y], ...] one per goal
    vehicle_goal: list[int] = field(default_factory=list)  # goal index of each vehicle
    layout: LayoutConfig = field(default_factory=LayoutConfig)  # n_vehicles > 0: generate them
    step_range: list[float] = field(default_factory=lambda: [0.1, 0.2])  # lambda_i ~ U[lo, hi]
    vehicle_radius: float = 0.25  # two vehicles touch below 2 radii
    safe_distance: float = 0.8  # Step 10: closer pairs are shifted apart
    goal_tolerance: float | None = 1.0  # arrived within this distance (null: never stop)
    core_radius: float = 1.0  # an obstacle's core: distance < core_radius * v_i
    max_steps: int = 1000
    dt: float = 0.1  # sample time T: log time of step k is k*dt
    clamp_at: ClampAt = ClampAt.end
    obstacles: ObstaclesConfig = field(default_factory=ObstaclesConfig)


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

    vehicles: CostSelection = CostSelection.first
    first: int = 8
    listed: list[int] = field(default_factory=list)


@dataclass
class RecordConfig:
    mcap: bool = True  # write run.mcap (the source of truth for the pipelines)
    rrd: bool = True  # write run.rrd (the Rerun recording)
    metrics: bool = True  # run the metrics stage on run.mcap at the end (needs mcap)
    costs: CostsConfig = field(default_factory=CostsConfig)
    map_cells: int = 200  # the obstacle map is sampled on map_cells x map_cells points
    block_steps: int = 50  # the Rerun recording is sent in columns of this many steps
    viewer: Viewer = Viewer.none  # also stream the Rerun recording to a live viewer
    viewer_url: str = "rerun+http://127.0.0.1:9876/proxy"  # for viewer=connect


@dataclass
class Config:
    seed: int = 0
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    record: RecordConfig = field(default_factory=RecordConfig)
