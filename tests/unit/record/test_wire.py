"""troop.record.mcap.wire: the numpy protobuf encoder (and the pose and cost messages built
with it) against the protobuf library's own parser and encoder."""

import dataclasses

import numpy as np
import pytest
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from google.protobuf.timestamp_pb2 import Timestamp

from troop.core.planners.base import CostTerms
from troop.core.sensing import KnownObstacles, Perception
from troop.core.state import StepRecord, TroopState
from troop.record.mcap import wire
from troop.record.mcap.messages import cost_bytes, pose_bytes, sensing_bytes
from troop.record.mcap.schema import CostVectors, Sensing


def test_varint_matches_the_protobuf_examples():
    assert wire.varint(0) == b"\x00"
    assert wire.varint(1) == b"\x01"
    assert wire.varint(127) == b"\x7f"
    assert wire.varint(150) == b"\x96\x01"  # the protobuf documentation's example
    assert wire.varint(300) == b"\xac\x02"


def step_record(m: int, n: int, rng: np.random.Generator) -> StepRecord:
    terms = [rng.normal(size=(m, n)) for _ in range(3)]
    costs = CostTerms(*terms, terms[0] + terms[1] + terms[2])
    headings = rng.uniform(-np.pi, np.pi, m)
    arrived = rng.random(m) < 0.5
    positions = rng.normal(size=(m, 2)) * 10
    state = TroopState(positions, np.zeros((m, 2)), headings, arrived, np.full(m, -1))
    return StepRecord(7, state, costs, 1.0, 0.0)


def test_poses_decode_to_the_positions_and_headings():
    rng = np.random.default_rng(1)
    step = step_record(5, 72, rng)
    message = PosesInFrame.FromString(pose_bytes(Timestamp(seconds=3, nanos=4), step))
    assert message.frame_id == "world"
    assert (message.timestamp.seconds, message.timestamp.nanos) == (3, 4)
    assert len(message.poses) == 5
    for pose, (x, y), heading in zip(message.poses, step.positions, step.headings, strict=True):
        assert (pose.position.x, pose.position.y, pose.position.z) == (x, y, 0.0)
        q = pose.orientation
        assert (q.x, q.y) == (0.0, 0.0)
        assert np.isclose(2 * np.arctan2(q.z, q.w), heading)


def test_poses_equal_the_library_encoding_after_parsing():
    rng = np.random.default_rng(2)
    step = step_record(3, 8, rng)
    ours = PosesInFrame.FromString(pose_bytes(Timestamp(seconds=1), step))
    theirs = PosesInFrame(timestamp=Timestamp(seconds=1), frame_id="world")
    for (x, y), h in zip(step.positions, step.headings, strict=True):
        pose = theirs.poses.add()
        pose.position.x, pose.position.y = x, y
        pose.orientation.z, pose.orientation.w = np.sin(h / 2), np.cos(h / 2)
    assert ours == theirs


def test_cost_vectors_decode_to_float32_terms():
    rng = np.random.default_rng(3)
    for n in (3, 31, 32, 72, 400):  # packed lengths around the one/two-byte varint boundary
        step = step_record(4, n, rng)
        message = CostVectors.FromString(cost_bytes(Timestamp(seconds=9), step, np.arange(4)))
        assert message.step == 7
        assert len(message.vehicles) == 4
        for i, vehicle in enumerate(message.vehicles):
            assert vehicle.vehicle == i
            c = step.costs
            assert c is not None
            for name in ("goal", "obstacle", "neighbour", "composite"):
                expected = getattr(c, name)[i].astype(np.float32)
                assert np.array_equal(np.array(getattr(vehicle, name), np.float32), expected)
            assert vehicle.chosen == c.chosen[i]
            assert vehicle.arrived == step.arrived[i]


def test_cost_vectors_of_selected_vehicles_carry_their_index():
    step = step_record(6, 16, np.random.default_rng(4))
    message = CostVectors.FromString(cost_bytes(Timestamp(), step, np.array([1, 4])))
    assert step.costs is not None
    assert [v.vehicle for v in message.vehicles] == [1, 4]
    for vehicle in message.vehicles:
        expected = step.costs.composite[vehicle.vehicle].astype(np.float32)
        assert np.array_equal(np.array(vehicle.composite, np.float32), expected)
        assert vehicle.chosen == step.costs.chosen[vehicle.vehicle]


@pytest.mark.parametrize("own", [False, True], ids=["shared estimates", "own estimates"])
def test_sensing_equals_the_library_encoding_after_parsing(own: bool) -> None:
    """M_l and the known masks as packed bits; the estimates of the cost vehicles 0 and 3 (NaN
    where unknown), whether the troop shares its estimates (n, 2) or each vehicle has its own."""
    rng = np.random.default_rng(5)
    m, n = 5, 11  # 55 mask bits: 7 bytes, the last one padded
    step = step_record(m, 8, rng)
    in_range = rng.random((m, n)) < 0.3
    known = in_range | (rng.random((m, n)) < 0.3)
    centres = rng.normal(size=(m, n, 2) if own else (n, 2))
    widths = rng.uniform(1, 2, size=(m, n) if own else n)
    seen = KnownObstacles(known, centres, widths, np.ones(n))
    step = dataclasses.replace(step, perception=Perception(seen, in_range, None))
    vehicles = np.array([0, 3])
    ours = Sensing.FromString(sensing_bytes(Timestamp(seconds=2), step, vehicles))
    theirs = Sensing(
        timestamp=Timestamp(seconds=2),
        step=7,
        n_vehicles=m,
        n_obstacles=n,
        in_range=np.packbits(in_range, bitorder="little").tobytes(),
        known=np.packbits(known, bitorder="little").tobytes(),
    )
    for i in vehicles:
        entry = theirs.estimates.add(vehicle=i)
        mine = centres[i] if own else centres
        entry.x.extend(np.where(known[i], mine[:, 0], np.nan))
        entry.y.extend(np.where(known[i], mine[:, 1], np.nan))
        entry.width.extend(np.where(known[i], widths[i] if own else widths, np.nan))
    assert len(ours.in_range) == 7
    assert ours.SerializeToString() == theirs.SerializeToString()  # NaN != NaN: compare bytes
    bits = np.unpackbits(np.frombuffer(ours.known, np.uint8), count=m * n, bitorder="little")
    np.testing.assert_array_equal(bits.reshape(m, n), known)
