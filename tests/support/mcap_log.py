"""The one helper that reads `run.mcap` in tests: with the `mcap` reader and the schemas stored
in the file (never with troop's own reader, `pipelines.read`, which tests check against it)."""

from __future__ import annotations

import json
import math
import struct
from collections import defaultdict
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

EPOCH_NS = int(datetime(2000, 1, 1, tzinfo=UTC).timestamp()) * 10**9  # log time of step 0
TOPICS = {  # every topic of run.mcap -> its schema
    "/vehicles/poses": "foxglove.PosesInFrame",
    "/vehicles/costs": "troop.CostVectors",
    "/world/obstacle_map": "foxglove.Grid",
    "/world/goals": "foxglove.SceneUpdate",
    "/world/obstacles": "foxglove.SceneUpdate",
}
OPTIONAL_TOPICS = {  # only when the option is on: obstacles move, sensing is not full
    "/world/obstacle_poses": "foxglove.PosesInFrame",
    "/vehicles/sensing": "troop.Sensing",
}


@dataclass
class Message:
    schema: str
    log_time: int
    publish_time: int
    sequence: int
    decoded: Any


@dataclass
class Log:
    summary: Any
    messages: dict[str, list[Message]]  # topic -> messages in log-time order
    metadata: dict[str, dict[str, Any]]  # record name -> {key: json.loads(value)}

    @property
    def world(self) -> dict[str, Any]:
        return self.metadata["troop.world"]

    @property
    def config(self) -> dict[str, Any]:
        return self.metadata["troop.config"]

    @property
    def status(self) -> dict[str, Any]:
        return self.metadata["troop.status"]

    def positions(self) -> np.ndarray:
        """(K+1, m, 2) logged positions."""
        return np.array(
            [[(p.position.x, p.position.y) for p in m.decoded.poses] for m in self.poses]
        )

    def points(self) -> np.ndarray:
        """(K+1, m, 3) logged positions with their z."""
        return np.array(
            [
                [(p.position.x, p.position.y, p.position.z) for p in m.decoded.poses]
                for m in self.poses
            ]
        )

    def quaternions(self) -> np.ndarray:
        """(K+1, m, 4) logged orientations (x, y, z, w)."""
        return np.array(
            [
                [
                    (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
                    for p in m.decoded.poses
                ]
                for m in self.poses
            ]
        )

    def headings(self) -> np.ndarray:
        """(K+1, m) headings from the logged quaternions about z."""
        return np.array(
            [
                [2.0 * math.atan2(p.orientation.z, p.orientation.w) for p in m.decoded.poses]
                for m in self.poses
            ]
        )

    def term(self, name: str) -> np.ndarray:
        """(K, m, N) one logged cost term ("goal", "obstacle", "neighbour", "composite")."""
        return np.array(
            [[list(getattr(v, name)) for v in m.decoded.vehicles] for m in self.costs],
            dtype=np.float32,
        )

    def obstacle_centres(self) -> np.ndarray:
        """(K+1, n, 2) the obstacles' logged centres per pose (moving obstacles)."""
        n = len(self.world["obstacle_weights"])
        return np.array(
            [[(p.position.x, p.position.y) for p in m.decoded.poses] for m in self.obstacle_poses]
        ).reshape(-1, n, 2)

    def mask(self, name: str) -> np.ndarray:
        """(K+1, m, n) a sensing mask ("in_range", "known"): row-major bits, the first in the
        lowest bit of a byte."""
        m, n = self.world["n_vehicles"], len(self.world["obstacle_weights"])
        return np.array(
            [
                np.unpackbits(np.frombuffer(getattr(s.decoded, name), np.uint8), bitorder="little")[
                    : m * n
                ].reshape(m, n)
                for s in self.sensing
            ],
            dtype=bool,
        )

    def estimates(self) -> np.ndarray:
        """(K+1, c, n, 3) each cost vehicle's x, y and width of every obstacle per pose."""
        return np.array(
            [
                [np.stack([e.x, e.y, e.width], axis=-1) for e in s.decoded.estimates]
                for s in self.sensing
            ]
        )

    @property
    def obstacle_poses(self) -> list[Message]:
        return self.messages.get("/world/obstacle_poses", [])

    @property
    def sensing(self) -> list[Message]:
        return self.messages.get("/vehicles/sensing", [])

    @property
    def poses(self) -> list[Message]:
        return self.messages.get("/vehicles/poses", [])

    @property
    def costs(self) -> list[Message]:
        return self.messages.get("/vehicles/costs", [])


def read_log(path: Path) -> Log:
    with path.open("rb") as file:
        reader = make_reader(file, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        messages: dict[str, list[Message]] = defaultdict(list)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            messages[channel.topic].append(
                Message(
                    schema.name, message.log_time, message.publish_time, message.sequence, decoded
                )
            )
        metadata = {
            record.name: {key: json.loads(value) for key, value in record.metadata.items()}
            for record in reader.iter_metadata()
        }
    return Log(summary, dict(messages), metadata)


def stamp_ns(timestamp: Any) -> int:
    return timestamp.seconds * 10**9 + timestamp.nanos


def log_time(k: int, dt: float) -> int:
    return EPOCH_NS + round(k * dt * 1e9)


CHUNK_OPCODE = 0x06


def chunks_on_disk(path: Path) -> int:
    """How many whole chunk records a log being written holds so far (record headers only: a
    record is an opcode byte and a little-endian u64 length)."""
    if not path.exists():
        return 0
    size = path.stat().st_size
    chunks, offset = 0, 8  # past the magic bytes
    with path.open("rb") as file:
        while offset + 9 <= size:
            file.seek(offset)
            opcode, length = struct.unpack("<BQ", file.read(9))
            if offset + 9 + length > size:
                break
            chunks += opcode == CHUNK_OPCODE
            offset += 9 + length
    return chunks


def first_chunk_offset(data: bytes) -> int:
    """Where a log's first chunk record starts (after the header and the metadata records)."""
    offset = 8
    while offset + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, offset)
        if opcode == CHUNK_OPCODE:
            return offset
        offset += 9 + length
    raise ValueError("no chunk record")
