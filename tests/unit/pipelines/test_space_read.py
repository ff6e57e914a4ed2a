"""pipelines.read on 3-D logs: poses decoded as (m, 3) positions and (m, 3) unit headings from
their quaternions (u = R(q) e_x), the world's points reshaped by D, and a 2-D log as before."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from google.protobuf.timestamp_pb2 import Timestamp
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from support.hand_log import CONFIG, NO_OBSTACLES, NO_OBSTACLES_3D, hand_scenario, moving, write_log
from support.mcap_log import read_log

from pipelines.read import decision_width, pose_array, quaternion_headings, read_run
from troop.core.space import contour_directions
from troop.core.world import Obstacles
from troop.record.mcap.messages import poses_in_frame

H = math.sqrt(0.5)


def logged(positions: np.ndarray, headings: np.ndarray) -> PosesInFrame:
    """The PosesInFrame message the MCAP recorder writes for these poses, parsed back."""
    message = PosesInFrame()
    message.ParseFromString(poses_in_frame(Timestamp(), positions, headings))
    return message


# --- the quaternions by hand -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("quaternion", "heading"),
    [
        ((0.0, 0.0, 0.0, 1.0), (1.0, 0.0, 0.0)),  # identity: +x
        ((0.0, 0.0, H, H), (0.0, 1.0, 0.0)),  # 90 degrees about z: +y
        ((0.0, -H, 0.0, H), (0.0, 0.0, 1.0)),  # -90 degrees about y: +z
        ((0.0, 0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)),  # 180 degrees about z: -x
        ((0.0, H, 0.0, H), (0.0, 0.0, -1.0)),  # 90 degrees about y: -z
        ((H, 0.0, 0.0, H), (1.0, 0.0, 0.0)),  # a roll about x leaves +x where it is
    ],
)
def test_a_quaternion_turns_x_onto_its_heading(
    quaternion: tuple[float, ...], heading: tuple[float, ...]
) -> None:
    u = quaternion_headings(np.array([quaternion]))
    np.testing.assert_allclose(u, [heading], atol=1e-15)


def test_a_yaw_in_the_plane_is_its_angle() -> None:
    """Columns (z, w) of a yaw theta: sin(theta / 2), cos(theta / 2) -> theta."""
    theta = np.array([0.0, 1.0, -2.5, math.pi / 2])
    q = np.stack([np.sin(theta / 2), np.cos(theta / 2)], axis=1)
    np.testing.assert_allclose(quaternion_headings(q), theta, atol=1e-15)


def test_poses_of_a_3d_message_by_hand() -> None:
    """Three drones heading +y, +z and -x, at heights 1, 2 and 3."""
    positions = np.array([[0.0, 1.0, 1.0], [2.0, 3.0, 2.0], [-1.0, -2.0, 3.0]])
    headings = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
    points, units = pose_array(logged(positions, headings), 3)
    np.testing.assert_array_equal(points, positions)
    assert units.shape == (3, 3)
    np.testing.assert_allclose(units, headings, atol=1e-15)


def test_a_2d_message_reads_as_before() -> None:
    positions, yaw = np.array([[0.0, 1.0], [2.0, -3.0]]), np.array([0.5, -3.0])
    points, headings = pose_array(logged(positions, yaw))
    np.testing.assert_array_equal(points, positions)
    assert headings.shape == (2,)
    np.testing.assert_allclose(headings, yaw, atol=1e-15)


def test_an_empty_message_has_no_poses() -> None:
    points, headings = pose_array(PosesInFrame(), 3)
    assert points.shape == (0, 3) and headings.shape == (0, 3)


# --- the property: a logged heading is read back -------------------------------------------------

raw_vectors = arrays(np.float64, (6, 3), elements=st.floats(-1, 1, allow_nan=False))


@settings(max_examples=200, deadline=None)
@given(raw_vectors, arrays(np.float64, (6, 3), elements=st.floats(-50, 50, allow_nan=False)))
def test_decoding_a_logged_heading_recovers_its_unit_vector(
    raw: np.ndarray, positions: np.ndarray
) -> None:
    """Any unit heading (-x and its neighbourhood among them) and any position: what the
    recorder writes, the reader reads back, to rounding."""
    norms = np.linalg.norm(raw, axis=1, keepdims=True)
    headings = np.where(norms > 1e-3, raw / np.maximum(norms, 1e-300), [[-1.0, 0.0, 0.0]])
    points, units = pose_array(logged(positions, headings), 3)
    np.testing.assert_array_equal(points, positions)
    np.testing.assert_allclose(units, headings, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(units, axis=1), 1.0, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, 5, elements=st.floats(-math.pi, math.pi, exclude_min=True)))
def test_decoding_a_logged_yaw_recovers_it(yaw: np.ndarray) -> None:
    _, headings = pose_array(logged(np.zeros((5, 2)), yaw))
    np.testing.assert_allclose(headings, yaw, atol=1e-12)


# --- whole logs ----------------------------------------------------------------------------------


def climb(tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray]:
    """Two drones: vehicle 0 climbs from (0, 0, 0) by unit steps along z, heading +z; vehicle 1
    flies along +y at height 5, heading +y, then turns to -x. One obstacle at (3, 2, 5)."""
    obstacles = Obstacles(np.array([[3.0, 2.0, 5.0]]), np.array([1.0]), np.array([2.0]))
    scenario = hand_scenario(
        np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 5.0]]),
        np.array([[0.0, 0.0, 3.0], [9.0, 9.0, 9.0]]),
        obstacles,
    )
    poses = np.array([[[0.0, 0.0, z], [1.0, z, 5.0]] for z in range(4)], dtype=float)
    up, ahead, back = [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]
    headings = np.array([[up, ahead]] * 3 + [[up, back]])
    return write_log(tmp_path / "climb", scenario, poses, headings=headings), poses, headings


def test_a_3d_log_reads_as_d_3_arrays(tmp_path: Path) -> None:
    folder, poses, headings = climb(tmp_path)
    log = read_run(folder)
    assert log.dims == 3 and log.world["dimensions"] == 3
    np.testing.assert_array_equal(log.positions, poses)
    np.testing.assert_allclose(log.headings, headings, atol=1e-15)
    np.testing.assert_array_equal(log.positions, read_log(folder / "run.mcap").points())
    assert log.targets.shape == (2, 3) and log.points("goals").shape == (2, 3)
    np.testing.assert_array_equal(log.true_centres, np.broadcast_to([[3.0, 2.0, 5.0]], (4, 1, 3)))
    n = CONFIG["planner"]["n_directions"]
    assert decision_width(log.world) == n and log.costs["composite"].shape == (3, 2, n)
    np.testing.assert_array_equal(log.world["contour_directions"], contour_directions(n, 3))
    assert log.obstacle_map.shape == (8, 8)  # the slice at mid-height, z = 0
    assert log.world["obstacle_map_height"] == 0.0


def test_moving_obstacles_of_a_3d_log_have_their_heights(tmp_path: Path) -> None:
    """An obstacle that sinks 1 a pose: its centres read back with their z."""
    obstacles = Obstacles(np.array([[0.0, 0.0, 9.0]]), np.ones(1), np.ones(1))
    scenario = hand_scenario(np.zeros((1, 3)), np.full((1, 3), 5.0), obstacles)
    centres = np.array([[[0.0, 0.0, 9.0 - k]] for k in range(3)])
    poses = np.zeros((3, 1, 3))
    log = read_run(write_log(tmp_path / "sinking", moving(scenario, centres), poses))
    assert log.obstacle_poses is not None
    np.testing.assert_array_equal(log.obstacle_poses, centres)
    np.testing.assert_array_equal(log.true_centres, centres)


def test_a_2d_log_has_no_dimensions_key_and_reads_in_the_plane(tmp_path: Path) -> None:
    scenario = hand_scenario(np.zeros((1, 2)), np.array([[3.0, 0.0]]), NO_OBSTACLES)
    log = read_run(write_log(tmp_path / "flat", scenario, np.zeros((2, 1, 2))))
    assert "dimensions" not in log.world and log.dims == 2
    assert log.positions.shape == (2, 1, 2) and log.headings.shape == (2, 1)
    assert log.true_centres.shape == (2, 0, 2) and log.targets.shape == (1, 2)


def test_an_empty_3d_world_has_no_obstacles(tmp_path: Path) -> None:
    scenario = hand_scenario(np.zeros((1, 3)), np.full((1, 3), 3.0), NO_OBSTACLES_3D)
    log = read_run(write_log(tmp_path / "empty", scenario, np.zeros((2, 1, 3))))
    assert log.true_centres.shape == (2, 0, 3)
