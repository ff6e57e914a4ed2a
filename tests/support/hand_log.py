"""Hand-made scenarios and run logs: known poses written with the project's own MCAP recorder
(`troop.record.mcap.recorder.McapRecorder`), for tests whose answers are worked out by hand.

In the plane (points [x, y]) or in 3-D (points [x, y, z]: the scenario's D is its starts'; a 3-D
log has the contour's `contour_directions`, the map's slice at mid-height and unit-vector
headings, as a `scenario.dimensions: 3` run has)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import Writer

from troop.config.schema import (
    ClampAt,
    ObstacleCombine,
    ObstacleMotion,
    SensingConfig,
    SensingMemory,
)
from troop.core.motion import ObstacleTrack
from troop.core.planners.base import Contour, CostTerms
from troop.core.planners.contour import contour_metadata
from troop.core.scenario import Scenario
from troop.core.sensing import Perception, RangeSensing
from troop.core.space import contour_headings
from troop.core.state import StepRecord, TroopState
from troop.core.world import Obstacles, Workspace, World, map_grid, map_height, obstacle_map
from troop.log_contract import LOG_FILE
from troop.record.mcap.recorder import McapRecorder
from troop.record.recorder import ObstacleMap, RunHeader, RunOutcome

N = 8  # contour points of the hand-made logs
CONFIG: dict[str, Any] = {  # the resolved config they log (what world_metadata reads)
    "seed": 0,
    "scenario": {"name": "hand"},
    "planner": {
        "n_directions": N,
        "contour_radius": 1.0,
        "w_obstacle": 1.0,
        "obstacle_combine": "sum",
        "obstacle_cutoff": None,
        "w_goal": 1.0,
        "goal_cost": "distance",
        "w_neighbour": 1.0,
        "neighbour_width": 0.5,
        "neighbour_cutoff": 4.0,
    },
}
NO_OBSTACLES = Obstacles(np.zeros((0, 2)), np.zeros(0), np.zeros(0))
NO_OBSTACLES_3D = Obstacles(np.zeros((0, 3)), np.zeros(0), np.zeros(0))
FULL_KNOWLEDGE = SensingConfig(None, SensingMemory.shared, None, 0.0, 2.0)
WORKSPACE = Workspace(np.array([-20.0, -20.0]), np.array([20.0, 20.0]))
WORKSPACE_3D = Workspace(np.full(3, -20.0), np.full(3, 20.0))  # its map's slice at z = 0


def hand_scenario(starts: np.ndarray, targets: np.ndarray, obstacles: Obstacles) -> Scenario:
    """Vehicle i heads for its own goal targets[i] (group i); unit steps, tolerance 0.5,
    radius 0.25, safe distance 0.8, core 1 width, in the box [-20, 20]^D (D: the starts')."""
    m = len(starts)
    return Scenario(
        name="hand",
        world=World(WORKSPACE if starts.shape[1] == 2 else WORKSPACE_3D, obstacles),
        goals=targets.copy(),
        starts=starts,
        targets=targets,
        vehicle_goal=np.arange(m),
        vehicle_group=np.arange(m),
        steps=np.full(m, 1.0),
        vehicle_radius=0.25,
        safe_distance=0.8,
        goal_tolerance=0.5,
        core_radius=1.0,
        max_steps=100,
        dt=0.1,
        clamp_at=ClampAt.end,
    )


def moving(scenario: Scenario, centres: np.ndarray) -> Scenario:
    """`scenario` with its obstacles at the (K+1, n, 2) `centres` at poses k = 0..K (a track
    given in full, logged as constant_velocity with speeds in [0, 1])."""
    world = scenario.world
    track = ObstacleTrack(
        ObstacleMotion.constant_velocity,
        world.workspace.lower,
        world.workspace.upper,
        [0.0, 1.0],
        np.random.default_rng(0),
        list(centres),
    )
    obstacles = replace(world.obstacles, centres=centres[0])
    return replace(scenario, world=World(world.workspace, obstacles, track))


def hand_header(
    scenario: Scenario,
    config: dict[str, Any],
    map_cells: int,
    recording_id: str = "hand",
    sensing: SensingConfig | None = None,
) -> RunHeader:
    """The header of a hand-made run: every vehicle's costs, M_p (sum) on a map_cells grid (in
    3-D its slice at mid-height), the contour of N angles (3-D: N lattice directions)."""
    planner = config["planner"]
    workspace = scenario.world.workspace
    points, size = map_grid(workspace, map_cells)

    def field_of(obstacles: Obstacles) -> np.ndarray:
        return obstacle_map(points, obstacles, ObstacleCombine.sum).astype(np.float32)

    contour = Contour(
        contour_headings(planner["n_directions"], scenario.dims), planner["contour_radius"]
    )
    keys = ("contour_radius", "w_obstacle", "obstacle_combine", "obstacle_cutoff", "w_goal")
    keys += ("goal_cost", "w_neighbour", "neighbour_width", "neighbour_cutoff")
    return RunHeader(
        scenario=scenario,
        contour=contour,
        planner_metadata={
            **contour_metadata(contour),
            **{key: planner[key] for key in keys},
            "neighbour_prediction": "last position plus last displacement",
        },
        obstacle_map=ObstacleMap(
            field_of(scenario.world.obstacles), workspace.lower[:2], size, map_height(workspace)
        ),
        config=config,
        cost_vehicles=np.arange(scenario.n_vehicles),
        recording_id=recording_id,
        sensing=FULL_KNOWLEDGE if sensing is None else sensing,
        field_of=field_of,
    )


def step_record(
    k: int,
    positions: np.ndarray,
    headings: np.ndarray | None = None,
    costs: CostTerms | None = None,
    obstacles: Obstacles | None = None,
    perception: Perception | None = None,
) -> StepRecord:
    """Pose k of a hand-made run: nobody has arrived (as far as the recorder is told). Headings
    default to theta = 0 in the plane, +x in 3-D."""
    m = len(positions)
    ahead = np.zeros(m) if positions.shape[1] == 2 else np.tile([1.0, 0.0, 0.0], (m, 1))
    state = TroopState(
        positions=positions,
        displacement=np.zeros_like(positions),
        headings=ahead if headings is None else headings,
        arrived=np.zeros(m, dtype=bool),
        arrival_step=np.full(m, -1),
    )
    return StepRecord(k, state, costs, math.inf, 0.0, obstacles, perception)


def write_log(
    folder: Path,
    scenario: Scenario,
    poses: np.ndarray,
    complete: bool = True,
    overrides: list[str] | None = None,
    config: dict[str, Any] | None = None,
    headings: np.ndarray | None = None,
    map_cells: int = 8,
    sensing: SensingConfig | None = None,
) -> Path:
    """Write (K+1, m, D) `poses` (and headings: (K+1, m) angles in the plane, (K+1, m, 3) unit
    vectors in 3-D) as `folder`/run.mcap; the costs of every step are composite = m_index,
    split 0.5 / 0.25 / 0.25 into the three terms (so the chosen direction is 0). With
    `overrides`, also the sweep job's .hydra/overrides.yaml. The obstacles of each pose are the
    scenario's (`moving`); with `sensing`, what the troop senses of them at the poses
    (troop.core.sensing, its noise drawn from seed 0)."""
    folder.mkdir(parents=True, exist_ok=True)
    m = poses.shape[1]
    config = config or CONFIG
    world = scenario.world
    sensor = None
    if sensing is not None:
        rng = np.random.default_rng(0)
        sensor = RangeSensing(sensing, m, world.obstacles, world.moving, rng)
    recorder = McapRecorder(folder / LOG_FILE)
    recorder.start(hand_header(scenario, config, map_cells, sensing=sensing))
    n = config["planner"]["n_directions"]
    composite = np.tile(np.arange(n, dtype=float), (m, 1))
    costs = CostTerms(composite * 0.5, composite * 0.25, composite * 0.25, composite)
    for k, positions in enumerate(poses):
        last = k == len(poses) - 1
        turn = None if headings is None else headings[k]
        obstacles = world.obstacles_at(k)
        seen = None if sensor is None else sensor.observe(k, positions, obstacles)
        cost = None if last else costs
        recorder.record(step_record(k, positions, turn, cost, obstacles, seen))
    recorder.close(RunOutcome(complete, len(poses) - 1, "max_steps" if complete else "Boom"))
    if overrides is not None:
        (folder / ".hydra").mkdir()
        (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    return folder


def foreign_mcap(path: Path) -> None:
    """A valid MCAP file that is not a troop run log."""
    with path.open("wb") as file:
        writer = Writer(file)
        writer.start()
        schema = writer.register_schema("x", "jsonschema", b"{}")
        channel = writer.register_channel("/chatter", "json", schema)
        writer.add_message(channel, log_time=1, data=b"{}", publish_time=1)
        writer.finish()
