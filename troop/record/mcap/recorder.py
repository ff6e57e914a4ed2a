"""`run.mcap`: the run's log, protobuf-encoded with Foxglove schemas (the source of truth).

Topics, schemas and metadata keys are the log contract's (`troop.log_contract`). The log time of
step k is EPOCH_NS + k dt, so the same config and seed give the same bytes.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.timestamp_pb2 import Timestamp
from mcap.reader import make_reader
from mcap.well_known import MessageEncoding
from mcap.writer import CompressionType, IndexType, Writer
from mcap_protobuf.schema import register_schema

from troop.core.state import StepRecord
from troop.log_contract import (
    COMPLETE,
    CONFIG,
    COSTS,
    EPOCH_NS,
    GOALS,
    INCOMPLETE,
    OBSTACLE_MAP,
    OBSTACLE_POSES,
    OBSTACLES,
    POSES,
    SENSING,
    STATUS,
    STATUS_FIELDS,
    WORLD,
)
from troop.record.mcap import messages
from troop.record.mcap.schema import CostVectors, Sensing
from troop.record.recorder import RunHeader, RunOutcome

CHUNK_STEPS = 1000  # a chunk is written at 1 MiB (mcap's default) or after this many steps
TOPICS = {
    POSES: PosesInFrame,
    COSTS: CostVectors,
    OBSTACLE_MAP: Grid,
    GOALS: SceneUpdate,
    OBSTACLES: SceneUpdate,
}


def run_topics(header: RunHeader) -> dict[str, Any]:
    """The topics of this run's log: TOPICS, then the obstacles' poses when they move and the
    sensing when it is not full (options that are off add nothing, so old runs keep their
    bytes)."""
    topics: dict[str, Any] = dict(TOPICS)
    if header.scenario.world.moving:
        topics[OBSTACLE_POSES] = PosesInFrame
    if not header.sensing.full:
        topics[SENSING] = Sensing
    return topics


class McapRecorder:
    """Streams a run into `path` (claimed by the app, still empty); `close` finishes the file."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def start(self, header: RunHeader) -> None:
        self.header = header
        self.dt = header.scenario.dt
        self.file = self.path.open("wb")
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
                for topic, message in run_topics(header).items()
            }
            self.sequence = dict.fromkeys(self.channels, 0)
            self.writer.add_metadata(WORLD, messages.world_metadata(header))
            self.writer.add_metadata(CONFIG, messages.config_metadata(header.config))
            stamp = self.stamp(0)
            self.write(OBSTACLE_MAP, 0, messages.grid(stamp, header.obstacle_map))
            self.write(GOALS, 0, messages.goal_scene(stamp, header))
            self.write(OBSTACLES, 0, messages.obstacle_scene(stamp, header))
            self.written, self.chunk_steps = self.file.tell(), 0
        except BaseException:
            self.file.close()
            self.path.unlink()  # nothing of the run is in it yet: no half-written log is left
            raise

    def log_time(self, k: int) -> int:
        return EPOCH_NS + round(k * self.dt * 1e9)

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

    def record(self, step: StepRecord) -> None:
        """Pose k: the obstacles' poses and the sensing first (when logged), then the vehicles'
        poses and costs, so that a log cut short that holds pose k holds the rest of it too."""
        k, stamp, vehicles = step.step, self.stamp(step.step), self.header.cost_vehicles
        if OBSTACLE_POSES in self.channels:
            self.write(OBSTACLE_POSES, k, messages.obstacle_pose_bytes(stamp, step))
        if SENSING in self.channels:
            self.write(SENSING, k, messages.sensing_bytes(stamp, step, vehicles))
        self.write(POSES, k, messages.pose_bytes(stamp, step))
        if step.costs is not None:
            self.write(COSTS, k, messages.cost_bytes(stamp, step, vehicles))
        self.bound_chunk()

    def bound_chunk(self) -> None:
        """Write the open chunk once it holds CHUNK_STEPS steps: a small troop's 1 MiB can be
        thousands of steps, and a killed run loses the chunk it was filling. Counted from the
        bytes written alone, so the same run gives the same file."""
        if self.file.tell() != self.written:  # the writer has just written a full chunk
            self.chunk_written()
            return
        self.chunk_steps += 1
        if self.chunk_steps >= CHUNK_STEPS:
            self.writer.flush()
            self.chunk_written()

    def chunk_written(self) -> None:
        """Put the chunk just written on the disk (fsync): a killed run or a power cut loses
        at most the chunk being filled."""
        self.file.flush()
        os.fsync(self.file.fileno())
        self.written, self.chunk_steps = self.file.tell(), 0

    def close(self, outcome: RunOutcome) -> None:
        values = (COMPLETE if outcome.complete else INCOMPLETE, outcome.steps, outcome.reason)
        status = {key: json.dumps(value) for key, value in zip(STATUS_FIELDS, values, strict=True)}
        try:
            try:
                self.writer.add_metadata(STATUS, status)
            finally:
                self.writer.finish()  # the summary and footer, whatever happened to the status
                self.file.flush()
                os.fsync(self.file.fileno())
        finally:
            self.file.close()


def logged_status(path: Path) -> str | None:
    """The status a finished log says (complete or incomplete); None if it says none or cannot
    be read (a log cut short)."""
    try:
        with path.open("rb") as file:
            for record in make_reader(file).iter_metadata():
                if record.name == STATUS:
                    return str(json.loads(record.metadata["status"]))
    except Exception:  # any unreadable file: no status to tell
        return None
    return None
