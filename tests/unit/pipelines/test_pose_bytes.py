"""Poses read in place (`pipelines.pose_bytes`): what protobuf decodes of troop's pose
messages, bit for bit, and None (the decoder's turn) for a message of any other shape."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from google.protobuf.message import DecodeError
from google.protobuf.timestamp_pb2 import Timestamp
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from mcap.records import Channel, Schema

from pipelines.pose_bytes import ENTRY, POSES_SCHEMA, PoseMessage, fixed_poses
from pipelines.read import Decoders, pose_array
from troop.log_contract import POSES
from troop.record.mcap.messages import POSE_LAYOUT, poses_in_frame

FIELDS = ("x", "y", "z")


def decoded(data: bytes) -> np.ndarray:
    """(m, 7) what protobuf reads of a PosesInFrame: x, y, z, qx, qy, qz, qw."""
    poses = PosesInFrame.FromString(data).poses
    return np.array(
        [
            [getattr(p.position, a) for a in FIELDS]
            + [getattr(p.orientation, a) for a in (*FIELDS, "w")]
            for p in poses
        ],
        dtype=float,
    ).reshape(-1, 7)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bits (a NaN's payload included)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and bool((a.view(np.uint64) == b.view(np.uint64)).all())


def test_the_entry_is_the_writers_layout() -> None:
    assert POSE_LAYOUT.template.tobytes() == ENTRY


values = st.floats(width=64) | st.sampled_from([0.0, -0.0, 1e-310, float("nan")])


@settings(max_examples=150, deadline=None)
@given(
    st.integers(0, 12).flatmap(lambda m: arrays(np.float64, (m, 3), elements=values)),
    st.integers(0, 2**40),
    st.booleans(),
)
def test_troops_poses_read_as_protobuf_reads_them(points, seconds, aerial) -> None:
    stamp = Timestamp(seconds=seconds % 2**31, nanos=seconds % 10**9)
    m = len(points)
    if aerial:
        with np.errstate(over="ignore", invalid="ignore"):
            norms = np.linalg.norm(points, axis=1, keepdims=True)
        ok = np.isfinite(norms) & (norms > 1e-3)
        headings = np.where(ok, points / np.where(ok, norms, 1.0), [[1.0, 0.0, 0.0]])
        data = poses_in_frame(stamp, points, headings)
    else:
        data = poses_in_frame(stamp, points[:, :2], np.nan_to_num(points[:, 2]) % 7.0)
    expected = decoded(data)
    found = fixed_poses(data, PosesInFrame.FromString)
    if m == 0:
        assert found is None  # no entry: the decoder reads the empty message
        return
    assert found is not None and same_bits(found, expected)
    dims = 3 if aerial else 2
    ours = pose_array(PoseMessage(data, PosesInFrame.FromString), dims)
    theirs = pose_array(PosesInFrame.FromString(data), dims)
    assert all(same_bits(a, b) for a, b in zip(ours, theirs, strict=True))


def test_a_message_of_another_shape_goes_to_the_decoder() -> None:
    message = PosesInFrame(frame_id="world")
    message.poses.append(Pose())  # every field zero: protobuf writes none of them
    message.poses[0].position.x = 2.5
    message.poses.append(Pose())
    data = message.SerializeToString()
    assert fixed_poses(data, PosesInFrame.FromString) is None
    read = pose_array(PoseMessage(data, PosesInFrame.FromString), 2)
    np.testing.assert_array_equal(read[0], [[2.5, 0.0], [0.0, 0.0]])


def test_any_changed_key_or_a_cut_entry_is_refused() -> None:
    data = poses_in_frame(Timestamp(seconds=3), np.ones((3, 2)), np.zeros(3))
    assert fixed_poses(data, PosesInFrame.FromString) is not None
    start = len(data) - 3 * len(ENTRY)
    # keys and lengths of the first entry (its first key made another string field's would
    # make it a field before the poses: the two others are then the poses, as protobuf reads)
    for offset in (1, 2, 3, 4, 13, 22, 31, 32, 33, 42, 51, 60):
        changed = bytearray(data)
        changed[start + offset] ^= 0x08
        assert fixed_poses(bytes(changed), PosesInFrame.FromString) is None, offset
    assert fixed_poses(data[:-1], PosesInFrame.FromString) is None
    assert (
        fixed_poses(data + b"\x08\x01", PosesInFrame.FromString) is None
    )  # a varint field after the poses


def test_bad_bytes_before_the_poses_fail_as_the_decoder_fails() -> None:
    """The fields before the poses (timestamp, frame) go through the decoder: bad bytes there
    raise as they do when protobuf reads the whole message."""
    data = poses_in_frame(Timestamp(seconds=3), np.ones((2, 2)), np.zeros(2))
    entries = data[-2 * len(ENTRY) :]
    for prefix in (
        b"\x12\x02\xff\xfe",  # a frame_id that is not UTF-8
        b"\x0a\x02\xff\xff",  # a timestamp whose bytes are no message
        b"\x02\x00",  # field number 0
    ):
        bad = prefix + entries
        with pytest.raises(DecodeError):
            PosesInFrame.FromString(bad)
        with pytest.raises(DecodeError):
            fixed_poses(bad, PosesInFrame.FromString)


def test_only_a_posesinframe_channel_is_read_in_place(tmp_path: Path) -> None:
    """A poses channel of another schema goes to its decoder whole."""
    data = poses_in_frame(Timestamp(seconds=3), np.ones((2, 2)), np.zeros(2))
    decoders = Decoders(tmp_path)
    decoders.found[7] = PosesInFrame.FromString  # the channel's decoder, made once
    channel = Channel(id=7, schema_id=1, topic=POSES, message_encoding="protobuf", metadata={})
    for name, kind in ((POSES_SCHEMA, PoseMessage), ("other.Poses", PosesInFrame)):
        schema = Schema(id=1, name=name, encoding="protobuf", data=b"")
        assert isinstance(decoders.message(channel, schema, data), kind)
