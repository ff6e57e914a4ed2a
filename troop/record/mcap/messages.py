"""The messages and metadata of `run.mcap`, built from the run's header and its steps.

Poses, cost vectors and sensing are encoded as numpy blocks (`wire`): one call per step, not per
vehicle.
"""

from __future__ import annotations

import json
from functools import cache
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector2_pb2 import Vector2
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp

from troop.core.sensing import KnownObstacles
from troop.core.state import StepRecord
from troop.log_contract import (
    COST_MESSAGE_FIELDS,
    EPOCH_NS,
    FRAME,
    MAP_FIELD,
    MASK_BIT_ORDER,
    OBSTACLE_ESTIMATES_FIELDS,
    SENSING_MESSAGE_FIELDS,
    TERMS,
    VEHICLE_COSTS_FIELDS,
    WORLD_DIMENSIONS,
    WORLD_MAP_HEIGHT,
    WORLD_MOTION,
    WORLD_SENSING,
    group_colour,
)
from troop.record.mcap import wire
from troop.record.mcap.schema import CostVectors, Sensing
from troop.record.recorder import ObstacleMap, RunHeader


def world_metadata(header: RunHeader) -> dict[str, str]:
    """Everything a reader needs to recompute each logged cost, one JSON text per key."""
    scenario = header.scenario
    workspace, obstacles = scenario.world.workspace, scenario.world.obstacles
    values = {
        "workspace": [workspace.lower.tolist(), workspace.upper.tolist()],
        "obstacle_centres": obstacles.centres.tolist(),
        "obstacle_weights": obstacles.weights.tolist(),
        "obstacle_widths": obstacles.widths.tolist(),
        "core_radius": scenario.core_radius,
        "goals": scenario.goals.tolist(),
        "vehicle_goal": scenario.vehicle_goal.tolist(),
        "vehicle_target": scenario.targets.tolist(),
        "vehicle_group": scenario.vehicle_group.tolist(),
        "vehicle_step": scenario.steps.tolist(),
        "vehicle_radius": scenario.vehicle_radius,
        "safe_distance": scenario.safe_distance,
        "goal_tolerance": scenario.goal_tolerance,
        **header.planner_metadata,
        "dt": scenario.dt,
        "epoch_ns": EPOCH_NS,
        "n_vehicles": scenario.n_vehicles,
        "cost_vehicles": header.cost_vehicles.tolist(),
        **options_metadata(header),
        **space_metadata(header),
    }
    return {key: json.dumps(value) for key, value in values.items()}


def options_metadata(header: RunHeader) -> dict[str, Any]:
    """The motion model, only when obstacles move, and the sensing parameters, only when
    sensing is not full: a run without them keeps its bytes."""
    values: dict[str, Any] = {}
    track = header.scenario.world.track
    if track is not None:
        values[WORLD_MOTION] = {
            "kind": track.kind.value,
            "speed_range": list(track.speed_range),
            "prediction": "last centre plus last displacement",  # with full knowledge
        }
    sensing = header.sensing
    if not sensing.full:
        values[WORLD_SENSING] = {
            "range": sensing.range,
            "memory": sensing.memory.value,
            "neighbour_range": sensing.neighbour_range,
            "position_noise": sensing.position_noise,
            "widening": sensing.widening,
        }
    return values


def space_metadata(header: RunHeader) -> dict[str, Any]:
    """In 3-D only (a run in the plane keeps its bytes): the dimension and the height of the
    obstacle map's slice."""
    if header.scenario.dims == 2:
        return {}
    return {WORLD_DIMENSIONS: 3, WORLD_MAP_HEIGHT: header.obstacle_map.height}


def flat_pose(x: float, y: float, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=Quaternion(w=1.0))


def point_pose(point: np.ndarray) -> Pose:
    """An identity-oriented pose at a (D,) point (z = 0 in the plane)."""
    return flat_pose(*(float(v) for v in point))


def map_pose(obstacle_map: ObstacleMap) -> Pose:
    """The grid's origin: the workspace's lowest x and y, at the slice's height in 3-D."""
    x, y = obstacle_map.lower
    return flat_pose(x, y, obstacle_map.height or 0.0)


def grid(stamp: Timestamp, obstacle_map: ObstacleMap) -> Grid:
    """foxglove.Grid of M_p: one FLOAT32 field, row 0 at the lowest y (in 3-D the slice at
    the map's height, which the grid's pose carries as its z)."""
    values = obstacle_map.values.astype("<f4")
    columns = values.shape[1]
    return Grid(
        timestamp=stamp,
        frame_id=FRAME,
        pose=map_pose(obstacle_map),
        column_count=columns,
        cell_size=Vector2(x=obstacle_map.cell_size[0], y=obstacle_map.cell_size[1]),
        row_stride=columns * 4,
        cell_stride=4,
        fields=[PackedElementField(name=MAP_FIELD, offset=0, type=PackedElementField.FLOAT32)],
        data=values.tobytes(),
    )


def goal_scene(stamp: Timestamp, header: RunHeader) -> SceneUpdate:
    """A sphere per goal in its group's colour, diameter 2 x goal tolerance."""
    s = header.scenario
    radius = s.goal_tolerance if s.goal_tolerance is not None else s.vehicle_radius
    update = SceneUpdate()
    for g, goal in enumerate(s.goals):
        entity = update.entities.add(timestamp=stamp, frame_id=FRAME, id=f"goal {g}")
        r, gr, b = (channel / 255.0 for channel in group_colour(g))
        entity.spheres.add(
            pose=point_pose(goal),
            size=Vector3(x=2 * radius, y=2 * radius, z=2 * radius if len(goal) == 3 else 0.05),
            color=Color(r=r, g=gr, b=b, a=0.6),
        )
    return update


def obstacle_scene(stamp: Timestamp, header: RunHeader) -> SceneUpdate:
    """Per obstacle a cylinder of diameter 2 v_i and one of its core (in 3-D: spheres)."""
    s = header.scenario
    obstacles = s.world.obstacles
    update = SceneUpdate()
    for i, (centre, width) in enumerate(zip(obstacles.centres, obstacles.widths, strict=True)):
        entity = update.entities.add(timestamp=stamp, frame_id=FRAME, id=f"obstacle {i}")
        pose = point_pose(centre)
        for diameter, alpha in ((2 * width, 0.25), (2 * s.core_radius * width, 0.8)):
            shapes = entity.cylinders if len(centre) == 2 else entity.spheres
            shapes.add(
                pose=pose,
                size=Vector3(x=diameter, y=diameter, z=0.1 if len(centre) == 2 else diameter),
                color=Color(r=0.8, g=0.1, b=0.1, a=alpha),
            )
    return update


POSE_LAYOUT = wire.layout(  # a foxglove.Pose entry of PosesInFrame.poses (field 3)
    wire.Message(
        3,
        (
            wire.Message(1, tuple(wire.Leaf(n, "double") for n in (1, 2, 3))),  # x, y, z
            wire.Message(2, tuple(wire.Leaf(n, "double") for n in (1, 2, 3, 4))),  # orientation
        ),
    )
)


TINY_SQUARE = 1e-300  # below it a sum of squares has lost digits (subnormal near 1e-308)


def orientations(headings: np.ndarray) -> tuple[np.ndarray, ...]:
    """Quaternion columns (x, y, z, w) turning the +x axis onto each heading: (m,) angles (a
    yaw) or (m, 3) unit vectors u (the rotation by the half-way vector h = (x + u) / |x + u|:
    w = h_x, (x, y, z) = x cross h = (0, -h_z, h_y); u = -x turns by pi about z). 1 + u_x is
    taken as (u_y^2 + u_z^2) / (1 - u_x) where u_x < 0, free of cancellation near -x; |h| by
    hypot where u_y^2 + u_z^2 is too small to keep its digits (within 1e-150 of -x)."""
    zeros = np.zeros(len(headings))
    if headings.ndim == 1:
        half = 0.5 * headings
        return zeros, zeros, np.sin(half), np.cos(half)
    ux, across = headings[:, 0], headings[:, 1:]
    sideways = np.einsum("ij,ij->i", across, across)
    ahead = np.where(ux < 0.0, sideways / (1.0 - np.minimum(ux, 0.0)), 1.0 + ux)  # 1 + u_x
    norms = np.sqrt(ahead * ahead + sideways)
    back = norms == 0.0  # u = -x exactly: h = +y
    tiny = (sideways < TINY_SQUARE) & (ux < 0.0) & ~back
    scale = 1.0 / np.where(back | tiny, 1.0, norms)
    hx, hy, hz = ahead * scale, across[:, 0] * scale, across[:, 1] * scale
    if tiny.any():
        h = np.stack([ahead[tiny], across[tiny, 0], across[tiny, 1]], axis=1)
        h /= np.hypot(h[:, 0], np.hypot(h[:, 1], h[:, 2]))[:, None]
        hx[tiny], hy[tiny], hz[tiny] = h.T
    return zeros, 0.0 - hz, np.where(back, 1.0, hy), hx  # 0 - h_z: +0.0 where h_z is 0


def poses_in_frame(stamp: Timestamp, positions: np.ndarray, headings: np.ndarray) -> bytes:
    """foxglove.PosesInFrame of (m, D) positions (z = 0 in the plane) turned to their (m,) or
    (m, 3) headings (`orientations`), encoded as one block."""
    height = positions[:, 2] if positions.shape[1] == 3 else np.zeros(len(positions))
    poses = POSE_LAYOUT.encode(positions[:, 0], positions[:, 1], height, *orientations(headings))
    return PosesInFrame(timestamp=stamp, frame_id=FRAME).SerializeToString() + poses.tobytes()


def pose_bytes(stamp: Timestamp, step: StepRecord) -> bytes:
    """The vehicles at pose k, in vehicle order, each turned to its heading."""
    return poses_in_frame(stamp, step.positions, step.headings)


def obstacle_pose_bytes(stamp: Timestamp, step: StepRecord) -> bytes:
    """The obstacles' true centres at pose k, in obstacle order, identity orientation."""
    assert step.obstacles is not None, "a moving world's step carries its obstacles"
    centres = step.obstacles.centres
    return poses_in_frame(stamp, centres, np.zeros(len(centres)))  # yaw 0: identity, in 3-D too


def packed_mask(mask: np.ndarray) -> bytes:
    """(m, n) bool -> row-major bits, the first in the lowest bit of a byte (log contract)."""
    return np.packbits(mask, axis=None, bitorder=MASK_BIT_ORDER).tobytes()


def estimates(
    obstacles: KnownObstacles, vehicles: np.ndarray, known: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(c,) vehicles' planned centres (c, n, 2) and widths (c, n), NaN where `known` (c, n)
    is False."""
    c, n = known.shape
    centres = obstacles.centres
    centres = centres[vehicles] if centres.ndim == 3 else np.broadcast_to(centres, (c, n, 2))
    widths = obstacles.widths
    widths = widths[vehicles] if widths.ndim == 2 else np.broadcast_to(widths, (c, n))
    return np.where(known[..., None], centres, np.nan), np.where(known, widths, np.nan)


@cache
def estimates_layout(n: int) -> wire.Layout:
    """A cost vehicle's entry of troop.Sensing.estimates over n obstacles."""
    field = OBSTACLE_ESTIMATES_FIELDS
    return wire.layout(
        wire.Message(
            SENSING_MESSAGE_FIELDS["estimates"],
            (
                wire.Leaf(field["vehicle"], "fixed32"),
                *(wire.Leaf(field[name], "doubles", n) for name in ("x", "y", "width")),
            ),
        )
    )


def sensing_bytes(stamp: Timestamp, step: StepRecord, vehicles: np.ndarray) -> bytes:
    """troop.Sensing of pose k: M_l (eq. 13) and the known obstacles of every vehicle, packed
    bits, and for the cost vehicles `vehicles` the estimates they plan with, as one block."""
    perception = step.perception
    assert perception is not None and perception.in_range is not None, "sensing is on"
    in_range = perception.in_range
    m, n = in_range.shape
    known = perception.obstacles.known
    known = np.ones((m, n), dtype=bool) if known is None else known
    centres, widths = estimates(perception.obstacles, vehicles, known[vehicles])
    entries = estimates_layout(n).encode(vehicles, centres[..., 0], centres[..., 1], widths)
    header = Sensing(
        timestamp=stamp,
        step=step.step,
        n_vehicles=m,
        n_obstacles=n,
        in_range=packed_mask(in_range),
        known=packed_mask(known),
    ).SerializeToString()
    return header + entries.tobytes()


@cache
def costs_layout(width: int) -> wire.Layout:
    """A vehicle's entry of troop.CostVectors.vehicles, terms of `width` values."""
    field = VEHICLE_COSTS_FIELDS
    return wire.layout(
        wire.Message(
            COST_MESSAGE_FIELDS["vehicles"],
            (
                *(wire.Leaf(field[term], "floats", width) for term in TERMS),
                wire.Leaf(field["chosen"], "fixed32"),
                wire.Leaf(field["arrived"], "bool"),
                wire.Leaf(field["vehicle"], "fixed32"),
            ),
        )
    )


def cost_bytes(stamp: Timestamp, step: StepRecord, vehicles: np.ndarray) -> bytes:
    """troop.CostVectors of step k for `vehicles` (indices), their entries encoded as one block."""
    c = step.costs
    assert c is not None, "the final pose has no cost vectors"
    columns = [getattr(c, term)[vehicles] for term in TERMS]
    columns += [c.chosen[vehicles], step.arrived[vehicles], vehicles]
    entries = costs_layout(c.goal.shape[1]).encode(*columns)
    header = CostVectors(timestamp=stamp, step=step.step).SerializeToString()
    return header + entries.tobytes()


def config_metadata(config: dict[str, Any]) -> dict[str, str]:
    """The resolved config, one JSON text per top-level entry."""
    return {key: json.dumps(value) for key, value in config.items()}
