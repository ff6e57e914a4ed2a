"""The metrics of 3-D logs, worked out by hand: path length, path ratio, separation, clearance
and core entries, heading change, all in three dimensions (a vehicle above another is not in
contact with it, nor is a drone under a ball inside its core); and the property that a run in a
horizontal plane of space has the metrics of the same run in the plane."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import cKDTree
from support.hand_log import hand_scenario, moving, write_log

from pipelines.metrics import StuckRule, metrics
from pipelines.read import LogError
from pipelines.vehicle_metrics import (
    ALL_PAIRS,
    heading_change,
    nearest_among_pairs,
    nearest_by_tree,
    nearest_neighbours,
)
from troop.core.world import Obstacles

UP, AHEAD, LEFT, BACK = [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]


@pytest.fixture()
def climb(tmp_path: Path) -> Path:
    """Vehicle 0 climbs (0, 0, 0) -> (0, 0, 3) by unit steps, heading +z, arrives at pose 3 and
    holds. Vehicle 1 hovers at (0, 0.3, 1) for poses 0..2 heading +x, then at (0, 0.3, 5.5)
    heading +y (pose 3) and -y (pose 4); its goal is (10, 0, 0). One ball of width 1 at
    (0, 0, 5). Seen from above every pose would be a contact and vehicle 0 inside the core."""
    obstacles = Obstacles(np.array([[0.0, 0.0, 5.0]]), np.array([1.0]), np.array([1.0]))
    scenario = hand_scenario(
        np.array([[0.0, 0.0, 0.0], [0.0, 0.3, 1.0]]),
        np.array([[0.0, 0.0, 3.0], [10.0, 0.0, 0.0]]),
        obstacles,
    )
    climber = [[0.0, 0.0, z] for z in (0.0, 1.0, 2.0, 3.0, 3.0)]
    hover = [[0.0, 0.3, 1.0]] * 3 + [[0.0, 0.3, 5.5]] * 2
    poses = np.stack([climber, hover], axis=1)
    headings = np.array([[UP, AHEAD]] * 3 + [[UP, LEFT], [UP, BACK]])
    return write_log(tmp_path / "climb", scenario, poses, headings=headings)


def test_metrics_of_a_3d_log_by_hand(climb: Path) -> None:
    summary = metrics(climb, StuckRule(window=3, progress=0.5))
    v0, v1 = pd.read_parquet(climb / "vehicles.parquet").to_dict("records")
    # vehicle 0: 3 unit steps up to its goal 3 away (2.5 to the tolerance's sphere)
    assert v0["arrived"] and v0["steps_to_arrive"] == 3
    assert v0["path_length"] == pytest.approx(3.0)
    assert v0["straight_line"] == pytest.approx(2.5)
    assert v0["path_ratio"] == pytest.approx(3.0 / 2.5)
    assert v0["final_distance"] == pytest.approx(0.0)
    # separations |(0, 0.3, 1)| = 1.044, 0.3, |(0, 0.3, -1)| = 1.044, |(0, 0.3, 2.5)| = 2.518
    # (twice): one pose below the safe distance and in contact, not five
    assert v0["min_separation"] == v1["min_separation"] == pytest.approx(0.3)
    assert v0["contacts"] == v1["contacts"] == 1
    assert v0["steps_below_safe"] == v1["steps_below_safe"] == 1
    # clearances to (0, 0, 5), width 1: vehicle 0 at best 2 (at z = 3); vehicle 1 at
    # (0, 0.3, 5.5): |(0, 0.3, 0.5)| = 0.583, inside the core at poses 3 and 4
    assert v0["min_clearance"] == pytest.approx(2.0) and v0["steps_in_core"] == 0
    assert v1["min_clearance"] == pytest.approx(math.hypot(0.3, 0.5))
    assert v1["steps_in_core"] == 2
    # vehicle 1: 4.5 up, never arrives; turns 0, 0, pi/2 (+x to +y), pi (+y to -y) over 4 steps
    assert not v1["arrived"] and math.isnan(v1["path_ratio"])
    assert v1["path_length"] == pytest.approx(4.5)
    assert v1["mean_heading_change"] == pytest.approx(1.5 * math.pi / 4)
    assert v0["mean_heading_change"] == 0.0
    assert v1["final_distance"] == pytest.approx(math.sqrt(100 + 0.09 + 5.5**2))
    assert v1["stuck"] and not v0["stuck"]  # it got 1.36 farther over the last 3 steps
    assert (summary["contacts"], summary["steps_in_core"], summary["arrived"]) == (2, 2, 1)
    assert summary["min_clearance"] == pytest.approx(math.hypot(0.3, 0.5))
    assert summary["mean_path_ratio"] == pytest.approx(1.2) and not summary["success"]


def test_a_moving_ball_is_judged_at_its_height(tmp_path: Path) -> None:
    """A drone walks x = -3..3 at height 0; a ball of width 2 above it at (0, 0, 10) drops to
    (0, 0, 0.5) from pose 3 on: inside its core at x = 0, 1 (|(x, 0, -0.5)| / 2 = 0.25, 0.56;
    at x = 2, 1.03); had it stayed up, never."""
    obstacles = Obstacles(np.array([[0.0, 0.0, 10.0]]), np.ones(1), np.array([2.0]))
    scenario = hand_scenario(np.array([[-3.0, 0.0, 0.0]]), np.array([[3.0, 0.0, 0.0]]), obstacles)
    centres = np.array([[[0.0, 0.0, 10.0]]] * 3 + [[[0.0, 0.0, 0.5]]] * 4)
    xs = np.arange(-3.0, 3.5)
    poses = np.stack([xs, np.zeros(7), np.zeros(7)], axis=1)[:, None, :]
    metrics(write_log(tmp_path / "drop", moving(scenario, centres), poses))
    vehicle = pd.read_parquet(tmp_path / "drop" / "vehicles.parquet").iloc[0]
    assert vehicle["steps_in_core"] == 2
    assert vehicle["min_clearance"] == pytest.approx(0.25)
    assert vehicle["path_length"] == pytest.approx(6.0)


def test_heading_change_between_unit_vectors_by_hand() -> None:
    previous = np.array([AHEAD, AHEAD, AHEAD, UP])
    half = math.sqrt(0.5)
    current = np.array([AHEAD, LEFT, [-1.0, 0.0, 0.0], [0.0, half, half]])
    np.testing.assert_allclose(
        heading_change(previous, current), [0.0, math.pi / 2, math.pi, math.pi / 4], atol=1e-15
    )


# --- the plane inside space ------------------------------------------------------------------


def embedded(points: np.ndarray, height: float) -> np.ndarray:
    """(..., 2) points of the plane -> (..., 3) the same points at `height`."""
    return np.concatenate([points, np.full((*points.shape[:-1], 1), height)], axis=-1)


def both_metrics(
    poses: np.ndarray, yaw: np.ndarray, targets: np.ndarray, height: float
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The vehicle tables of one run logged in the plane and at `height` in space, headings
    (cos, sin, 0) of the yaws; one obstacle, at (1, 2) (at `height`)."""
    plane = Obstacles(np.array([[1.0, 2.0]]), np.array([3.0]), np.array([1.5]))
    space = Obstacles(embedded(plane.centres, height), plane.weights, plane.widths)
    units = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)
    tables = []
    with tempfile.TemporaryDirectory() as folder:
        for name, obstacles, points, headings, goals in (
            ("plane", plane, poses, yaw, targets),
            ("space", space, embedded(poses, height), units, embedded(targets, height)),
        ):
            scenario = hand_scenario(points[0], goals, obstacles)
            run = write_log(Path(folder) / name, scenario, points, headings=headings)
            metrics(run, StuckRule(window=2, progress=0.5))
            tables.append(pd.read_parquet(run / "vehicles.parquet"))
    return tables[0], tables[1]


coordinates = st.floats(-15, 15, allow_nan=False)


@settings(max_examples=25, deadline=None)
@given(
    arrays(np.float64, (5, 3, 2), elements=coordinates),
    arrays(np.float64, (5, 3), elements=st.floats(-3.0, 3.0)),
    arrays(np.float64, (3, 2), elements=coordinates),
    st.floats(-15, 15),
)
def test_a_run_in_a_horizontal_plane_has_the_metrics_of_the_plane(
    poses: np.ndarray, yaw: np.ndarray, targets: np.ndarray, height: float
) -> None:
    """Any 3 vehicles over 4 steps, at any height: every metric of the 3-D log equals the 2-D
    log's (counts exactly, lengths and angles to rounding)."""
    plane, space = both_metrics(poses, yaw, targets, height)
    exact = ["arrived", "steps_to_arrive", "steps_below_safe", "contacts", "steps_in_core", "stuck"]
    pd.testing.assert_frame_equal(plane[exact], space[exact])
    close = ["path_length", "straight_line", "path_ratio", "final_distance", "min_separation"]
    close += ["min_clearance", "mean_heading_change"]
    pd.testing.assert_frame_equal(plane[close], space[close], rtol=1e-9, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    st.integers(2, ALL_PAIRS + 3).flatmap(
        lambda m: arrays(
            np.float64,
            (m, 2 + m % 2),  # 2-D and 3-D troops
            elements=st.floats(-1e150, 1e150) | st.sampled_from([0.0, 1e-9, 3.0]),
        )
    )
)
def test_all_pairs_and_the_kd_tree_give_the_same_nearest_distances(positions):
    """Up to ALL_PAIRS vehicles and a few beyond (2-D, 3-D, coinciding ones): both ways give the
    same bits, and the KD-tree's own distances to rounding."""
    pairs, tree = nearest_among_pairs(positions), nearest_by_tree(positions)
    assert (pairs.view(np.uint64) == tree.view(np.uint64)).all()
    scipy = np.asarray(cKDTree(positions).query(positions, k=2)[0])[:, 1]
    np.testing.assert_allclose(pairs, scipy, rtol=1e-15, atol=0)
    assert nearest_neighbours(positions[None, :1]).tolist() == [[math.inf]]


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_pose_that_is_not_finite_is_refused_in_one_line(tmp_path: Path, bad: float) -> None:
    """A NaN or an infinite position in a log: one LogError naming the pose (a KD-tree of a
    large troop raised ValueError, all pairs of a small one would have gone on)."""
    obstacles = Obstacles(np.array([[5.0, 5.0]]), np.ones(1), np.array([1.0]))
    scenario = hand_scenario(np.zeros((2, 2)), np.array([[3.0, 0.0], [0.0, 3.0]]), obstacles)
    poses = np.array([[[0.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [bad, 1.0]]])
    log = write_log(tmp_path / "bad", scenario, poses)
    with pytest.raises(LogError, match="pose 1 has a position that is not finite"):
        metrics(log)
