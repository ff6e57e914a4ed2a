"""`run.mcap`: the run's log, protobuf-encoded with Foxglove schemas (the source of truth).

Topics: /vehicles/poses (foxglove.PosesInFrame, k = 0..K), /vehicles/costs (troop.CostVectors,
k = 0..K-1), /world/obstacle_map (foxglove.Grid), /world/goals and /world/obstacles
(foxglove.SceneUpdate). Metadata: troop.world, troop.config, troop.status (JSON per key).
Log time of step k is EPOCH_NS + k*dt, so the same config and seed give the same bytes.
"""

from __future__ import annotations

import json
from pathlib import Path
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
from mcap.well_known import MessageEncoding
from mcap.writer import CompressionType, IndexType, Writer
from mcap_protobuf.schema import register_schema

from troop.config import ObstacleCombine
from troop.planner import contour_angles
from troop.record import wire
from troop.record.cost_schema import CostVectors
from troop.record.palette import group_colour
from troop.recorder import RunOutcome, StepRecord
from troop.simulation import Scenario
from troop.world import map_grid, obstacle_map

EPOCH_NS = 946_684_800 * 10**9  # 2000-01-01T00:00:00Z: log time of step 0
FRAME = "world"
TOPICS = {
    "/vehicles/poses": PosesInFrame,
    "/vehicles/costs": CostVectors,
    "/world/obstacle_map": Grid,
    "/world/goals": SceneUpdate,
    "/world/obstacles": SceneUpdate,
}


def world_metadata(scenario: Scenario, planner: dict[str, Any]) -> dict[str, str]:
    """Everything a reader needs to recompute each logged cost, one JSON text per key."""
    values = {
        "workspace": [scenario.workspace.lower.tolist(), scenario.workspace.upper.tolist()],
        "obstacle_centres": scenario.obstacles.centres.tolist(),
        "obstacle_weights": scenario.obstacles.weights.tolist(),
        "obstacle_widths": scenario.obstacles.widths.tolist(),
        "core_radius": scenario.core_radius,
        "goals": scenario.goals.tolist(),
        "vehicle_goal": scenario.vehicle_goal.tolist(),
        "vehicle_target": scenario.targets.tolist(),
        "vehicle_group": scenario.vehicle_group.tolist(),
        "vehicle_step": scenario.steps.tolist(),
        "vehicle_radius": scenario.vehicle_radius,
        "safe_distance": scenario.safe_distance,
        "goal_tolerance": scenario.goal_tolerance,
        "contour_angles": contour_angles(planner["n_directions"]).tolist(),
        "contour_radius": planner["contour_radius"],
        "w_obstacle": planner["w_obstacle"],
        "obstacle_combine": planner["obstacle_combine"],
        "obstacle_cutoff": planner["obstacle_cutoff"],
        "w_goal": planner["w_goal"],
        "goal_cost": planner["goal_cost"],
        "w_neighbour": planner["w_neighbour"],
        "neighbour_width": planner["neighbour_width"],
        "neighbour_cutoff": planner["neighbour_cutoff"],
        "neighbour_prediction": "last position plus last displacement",
        "dt": scenario.dt,
        "epoch_ns": EPOCH_NS,
        "n_vehicles": scenario.n_vehicles,
    }
    return {key: json.dumps(value) for key, value in values.items()}


class McapRecorder:
    """Streams a run into `path` (which must not exist yet); `close` finishes the file."""

    def __init__(
        self,
        path: Path,
        scenario: Scenario,
        config: dict[str, Any],
        cost_vehicles: np.ndarray,
        map_cells: int,
    ) -> None:
        self.scenario = scenario
        self.cost_vehicles = cost_vehicles
        self.file = open(path, "wb")  # noqa: SIM115 (closed in close(); the run claimed the path)
        try:
            self.writer = Writer(
                self.file,
                compression=CompressionType.ZSTD,
                index_types=IndexType.ALL & ~IndexType.ATTACHMENT,
            )
            self.writer.start(profile="", library="troop")
            self.channels = {
                topic: self.writer.register_channel(
                    topic, MessageEncoding.Protobuf, register_schema(self.writer, message)
                )
                for topic, message in TOPICS.items()
            }
            self.sequence = dict.fromkeys(TOPICS, 0)
            world = world_metadata(scenario, config["planner"])
            world["cost_vehicles"] = json.dumps(cost_vehicles.tolist())
            self.writer.add_metadata("troop.world", world)
            self.writer.add_metadata("troop.config", {k: json.dumps(v) for k, v in config.items()})
            self.write_world(map_cells, config["planner"]["obstacle_combine"])
        except BaseException:
            self.file.close()
            path.unlink()  # nothing of the run is in it yet: no half-written log is left
            raise

    def log_time(self, k: int) -> int:
        return EPOCH_NS + round(k * self.scenario.dt * 1e9)

    def stamp(self, k: int) -> Timestamp:
        return Timestamp(seconds=self.log_time(k) // 10**9, nanos=self.log_time(k) % 10**9)

    def write(self, topic: str, k: int, message: Any) -> None:
        """Add a message (a protobuf object, or its encoded bytes) at the log time of step k."""
        data = message if isinstance(message, bytes) else message.SerializeToString()
        self.writer.add_message(
            self.channels[topic],
            log_time=self.log_time(k),
            data=data,
            publish_time=self.log_time(k),
            sequence=self.sequence[topic],
        )
        self.sequence[topic] += 1

    def write_world(self, cells: int, combine: str) -> None:
        s = self.scenario
        points, size = map_grid(s.workspace, cells)
        field = obstacle_map(points, s.obstacles, ObstacleCombine(combine)).astype("<f4")
        grid = Grid(
            timestamp=self.stamp(0),
            frame_id=FRAME,
            pose=Pose(
                position=Vector3(x=s.workspace.lower[0], y=s.workspace.lower[1]),
                orientation=Quaternion(w=1.0),
            ),
            column_count=cells,
            cell_size=Vector2(x=size[0], y=size[1]),
            row_stride=cells * 4,
            cell_stride=4,
            fields=[PackedElementField(name="M_p", offset=0, type=PackedElementField.FLOAT32)],
            data=field.tobytes(),
        )
        self.write("/world/obstacle_map", 0, grid)
        self.write("/world/goals", 0, self.goal_scene())
        self.write("/world/obstacles", 0, self.obstacle_scene())

    def goal_scene(self) -> SceneUpdate:
        s = self.scenario
        radius = s.goal_tolerance if s.goal_tolerance is not None else s.vehicle_radius
        update = SceneUpdate()
        for g, goal in enumerate(s.goals):
            entity = update.entities.add(timestamp=self.stamp(0), frame_id=FRAME, id=f"goal {g}")
            r, gr, b = group_colour(g) / 255.0
            entity.spheres.add(
                pose=Pose(position=Vector3(x=goal[0], y=goal[1]), orientation=Quaternion(w=1.0)),
                size=Vector3(x=2 * radius, y=2 * radius, z=0.05),
                color=Color(r=r, g=gr, b=b, a=0.6),
            )
        return update

    def obstacle_scene(self) -> SceneUpdate:
        s = self.scenario
        update = SceneUpdate()
        for i, (centre, width) in enumerate(
            zip(s.obstacles.centres, s.obstacles.widths, strict=True)
        ):
            entity = update.entities.add(
                timestamp=self.stamp(0), frame_id=FRAME, id=f"obstacle {i}"
            )
            pose = Pose(position=Vector3(x=centre[0], y=centre[1]), orientation=Quaternion(w=1.0))
            for diameter, alpha in ((2 * width, 0.25), (2 * s.core_radius * width, 0.8)):
                entity.cylinders.add(
                    pose=pose,
                    size=Vector3(x=diameter, y=diameter, z=0.1),
                    color=Color(r=0.8, g=0.1, b=0.1, a=alpha),
                )
        return update

    def record(self, step: StepRecord) -> None:
        k = step.step
        self.write("/vehicles/poses", k, pose_bytes(self.stamp(k), step))
        if step.costs is not None:
            self.write("/vehicles/costs", k, cost_bytes(self.stamp(k), step, self.cost_vehicles))

    def close(self, outcome: RunOutcome) -> None:
        status = {
            "status": json.dumps("complete" if outcome.complete else "incomplete"),
            "steps": json.dumps(outcome.steps),
            "reason": json.dumps(outcome.reason),
        }
        try:
            self.writer.add_metadata("troop.status", status)
            self.writer.finish()
        finally:
            self.file.close()


def pose_bytes(stamp: Timestamp, step: StepRecord) -> bytes:
    """foxglove.PosesInFrame of pose k, the poses encoded as one block."""
    m = len(step.positions)
    zeros = np.zeros(m)
    half = 0.5 * step.headings
    position = wire.submessages(
        1,
        np.hstack(
            [
                wire.doubles(1, step.positions[:, 0]),
                wire.doubles(2, step.positions[:, 1]),
                wire.doubles(3, zeros),
            ]
        ),
    )
    orientation = wire.submessages(
        2,
        np.hstack(
            [
                wire.doubles(1, zeros),
                wire.doubles(2, zeros),
                wire.doubles(3, np.sin(half)),
                wire.doubles(4, np.cos(half)),
            ]
        ),
    )
    poses = wire.submessages(3, np.hstack([position, orientation]))
    return PosesInFrame(timestamp=stamp, frame_id=FRAME).SerializeToString() + poses.tobytes()


def cost_bytes(stamp: Timestamp, step: StepRecord, vehicles: np.ndarray) -> bytes:
    """troop.CostVectors of step k for `vehicles` (indices), their entries encoded as one block."""
    c = step.costs
    columns = [
        wire.packed_floats(1, c.goal[vehicles]),
        wire.packed_floats(2, c.obstacle[vehicles]),
        wire.packed_floats(3, c.neighbour[vehicles]),
        wire.packed_floats(4, c.composite[vehicles]),
        wire.fixed32s(5, c.chosen[vehicles]),
        wire.bools(6, step.arrived[vehicles]),
        wire.fixed32s(7, vehicles),
    ]
    entries = wire.submessages(3, np.hstack(columns))
    header = CostVectors(timestamp=stamp, step=step.step).SerializeToString()
    return header + entries.tobytes()
