"""A log's poses read from their bytes: troop writes a foxglove.PosesInFrame's poses as entries
of one fixed layout (every field present, `troop.record.mcap.wire`), so a whole pose of any
troop is one (m, 7) array of doubles in place, without a protobuf object per vehicle.

`fixed_poses` checks every byte of the entries that is not a value (each entry's keys and
lengths, and that the entries fill the message after its other fields), and has the decoder
read those other fields (the timestamp, the frame): a message of any other shape (another
writer's, a zero field left out) is None, for the decoder to read whole. Where it reads, it
reads what the decoder reads: the same doubles, bit for bit (tests/unit/pipelines).
Only a channel whose schema is foxglove.PosesInFrame is read so (`POSES_SCHEMA`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

POSES_SCHEMA = "foxglove.PosesInFrame"
LENGTH = 2  # the wire type of a submessage or a string
POSES_KEY = 3 << 3 | LENGTH  # PosesInFrame.poses, field 3 (1: timestamp, 2: frame_id)
ENTRY = bytes.fromhex(  # a Pose entry with its seven values zero: keys, lengths, slots
    "1a43"  # field 3 (poses), 67 bytes
    "0a1b"
    + "".join(f"{tag}{'00' * 8}" for tag in ("09", "11", "19"))  # position x, y, z
    # orientation x, y, z, w
    + "1224"
    + "".join(f"{tag}{'00' * 8}" for tag in ("09", "11", "19", "21"))
)
VALUES = np.array([5, 14, 23, 34, 43, 52, 61])  # where x, y, z, qx, qy, qz, qw start
VALUE_BYTES = (VALUES[:, None] + np.arange(8)).ravel()  # (56,) every byte of a value
FIXED_BYTES = np.setdiff1d(np.arange(len(ENTRY)), VALUE_BYTES)  # the keys and lengths
TEMPLATE = np.frombuffer(ENTRY, np.uint8)[FIXED_BYTES]


def poses_start(data: bytes) -> int | None:
    """Where the first pose entry starts, after length-delimited fields of one-byte keys and
    lengths only (None: no pose, or anything else first: the decoder reads that)."""
    at = 0
    while at + 1 < len(data):
        key, size = data[at], data[at + 1]
        if key == POSES_KEY:
            return at
        if key & 7 != LENGTH or key >= 0x80 or size >= 0x80:
            return None
        at += 2 + size
    return None


def fixed_poses(data: bytes, decoder: Callable[[bytes], Any]) -> np.ndarray | None:
    """(m, 7) x, y, z, qx, qy, qz, qw of a PosesInFrame message whose poses are troop's entries
    and end it; None for a message of another shape. The fields before the poses are decoded
    (`decoder`, raising as it does on bad bytes there)."""
    start = poses_start(data)
    if start is None or (len(data) - start) % len(ENTRY):
        return None
    rows = np.frombuffer(data, np.uint8, offset=start).reshape(-1, len(ENTRY))
    if not (rows[:, FIXED_BYTES] == TEMPLATE).all():
        return None
    decoder(data[:start])
    values = np.ascontiguousarray(rows[:, VALUE_BYTES])  # (m, 56): the gather may be F-ordered
    return values.view("<f8")  # (m, 7) doubles


@dataclass(frozen=True)
class PoseMessage:
    """A poses message as logged: its bytes, and the protobuf decoder for any other shape."""

    data: bytes
    decoder: Callable[[bytes], Any]

    def columns(self) -> np.ndarray | None:
        return fixed_poses(self.data, self.decoder)

    def decoded(self) -> Any:
        return self.decoder(self.data)
