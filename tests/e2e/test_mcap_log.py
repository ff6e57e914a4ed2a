"""run.mcap of the shared runs, read back with the `mcap` reader (support.mcap_log) and checked
against what its own metadata says, recomputed here from scratch (not with troop's functions):
the topics, one pose and one cost vector per step, the planner's terms, the map and the scenes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from support.mcap_log import EPOCH_NS, TOPICS, Log, log_time, stamp_ns

# --- the planner's terms, recomputed from the metadata alone -----------------------------------


def unit(angles: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def obstacle_peaks(points: np.ndarray, world: dict[str, Any]) -> np.ndarray:
    """(..., 2) points -> (..., n) c_j exp(-||x - x_j||^2 / v_j^2) of every obstacle."""
    centres = np.asarray(world["obstacle_centres"], dtype=float).reshape(-1, 2)
    weights = np.asarray(world["obstacle_weights"], dtype=float)
    widths = np.asarray(world["obstacle_widths"], dtype=float)
    d2 = np.sum((points[..., None, :] - centres) ** 2, axis=-1)
    return weights * np.exp(-d2 / widths**2)


def combine(peaks: np.ndarray, how: str) -> np.ndarray:
    if peaks.shape[-1] == 0:
        return np.zeros(peaks.shape[:-1])
    return peaks.sum(axis=-1) if how == "sum" else peaks.max(axis=-1)


def expected_terms(
    world: dict[str, Any], positions: np.ndarray, predicted: np.ndarray
) -> dict[str, np.ndarray]:
    """The weighted (m, N) goal, obstacle and neighbour terms at one pose, from the metadata."""
    r = world["contour_radius"]
    points = positions[:, None, :] + r * unit(np.asarray(world["contour_angles"]))  # (m, N, 2)

    peaks = obstacle_peaks(points, world)  # (m, N, n)
    if world.get("obstacle_cutoff") is not None:  # obstacles beyond r + cutoff * v_j are left out
        centres = np.asarray(world["obstacle_centres"], dtype=float).reshape(-1, 2)
        widths = np.asarray(world["obstacle_widths"], dtype=float)
        far = np.linalg.norm(positions[:, None, :] - centres, axis=-1)  # (m, n)
        near = far < r + world["obstacle_cutoff"] * widths
        peaks = np.where(near[:, None, :], peaks, 0.0)
    obstacle = world["w_obstacle"] * combine(peaks, world["obstacle_combine"])

    targets = np.asarray(world["vehicle_target"], dtype=float)
    squared = np.sum((points - targets[:, None, :]) ** 2, axis=-1)
    g = squared if world["goal_cost"] == "squared" else np.sqrt(squared)
    goal = world["w_goal"] * g

    m = len(positions)
    s = world["neighbour_width"]
    reach = r + world["neighbour_cutoff"] * s
    pair = np.linalg.norm(positions[:, None, :] - predicted[None, :, :], axis=-1) < reach
    pair &= ~np.eye(m, dtype=bool)  # (i, j): i sees j's peak
    d2 = np.sum((points[:, :, None, :] - predicted[None, None, :, :]) ** 2, axis=-1)  # (m,N,m)
    neighbour = world["w_neighbour"] * np.sum(np.exp(-d2 / s**2) * pair[:, None, :], axis=-1)
    return {"goal": goal, "obstacle": obstacle, "neighbour": neighbour}


# --- the log ---------------------------------------------------------------------------------


def test_mcap_has_a_summary_and_the_five_topics(any_log: Log) -> None:
    log = any_log
    assert log.summary is not None
    channels = {c.topic: c for c in log.summary.channels.values()}
    assert {t: log.summary.schemas[c.schema_id].name for t, c in channels.items()} == TOPICS
    assert all(c.message_encoding == "protobuf" for c in channels.values())
    counts = log.summary.statistics.channel_message_counts
    assert {t: counts[c.id] for t, c in channels.items()} == {
        t: len(log.messages[t]) for t in TOPICS
    }
    for topic in ("/world/obstacle_map", "/world/goals", "/world/obstacles"):
        (message,) = log.messages[topic]
        assert message.log_time == message.publish_time == EPOCH_NS


def test_poses_one_per_step_at_epoch_plus_k_dt(any_log: Log) -> None:
    log = any_log
    steps, dt, m = log.status["steps"], log.world["dt"], log.world["n_vehicles"]
    assert dt == log.config["scenario"]["dt"]
    assert log.world["epoch_ns"] == EPOCH_NS
    assert len(log.poses) == steps + 1
    for k, message in enumerate(log.poses):
        assert message.schema == "foxglove.PosesInFrame"
        assert message.log_time == message.publish_time == log_time(k, dt)
        assert message.sequence == k
        assert stamp_ns(message.decoded.timestamp) == log_time(k, dt)
        assert message.decoded.frame_id == "world"
        assert len(message.decoded.poses) == m
        for pose in message.decoded.poses:
            q = pose.orientation
            assert pose.position.z == 0.0
            assert (q.x, q.y) == (0.0, 0.0)
            assert q.z**2 + q.w**2 == pytest.approx(1.0)

    # vehicle order: pose 0 is the configured starts, in order
    scenario = log.config["scenario"]
    if scenario["starts"]:
        np.testing.assert_allclose(log.positions()[0], scenario["starts"])
    lower, upper = np.asarray(log.world["workspace"])
    assert np.all((log.positions() >= lower - 1e-9) & (log.positions() <= upper + 1e-9))


def test_headings_start_toward_the_goal_then_follow_the_chosen_direction(any_log: Log) -> None:
    log = any_log
    positions, headings = log.positions(), log.headings()
    targets = np.asarray(log.world["vehicle_target"])
    to_goal = targets - positions[0]
    np.testing.assert_allclose(
        unit(headings[0]), to_goal / np.linalg.norm(to_goal, axis=1)[:, None], atol=1e-9
    )
    angles = np.asarray(log.world["contour_angles"])
    for k, message in enumerate(log.costs, start=1):
        for i, vehicle in enumerate(message.decoded.vehicles):
            expected = angles[vehicle.chosen] if not vehicle.arrived else headings[k - 1, i]
            np.testing.assert_allclose(unit(headings[k, i]), unit(expected), atol=1e-9)


def test_costs_one_per_step_with_n_directions_and_argmin_choice(any_log: Log) -> None:
    log = any_log
    steps, dt, m = log.status["steps"], log.world["dt"], log.world["n_vehicles"]
    n = log.config["planner"]["n_directions"]
    assert len(log.world["contour_angles"]) == n
    np.testing.assert_allclose(log.world["contour_angles"], np.arange(n) * 2 * np.pi / n)
    assert len(log.costs) == steps
    for k, message in enumerate(log.costs):
        costs = message.decoded
        assert message.log_time == message.publish_time == log_time(k, dt)
        assert stamp_ns(costs.timestamp) == log_time(k, dt)
        assert costs.step == k
        assert len(costs.vehicles) == m
        for vehicle in costs.vehicles:
            terms = {
                name: np.asarray(getattr(vehicle, name), dtype=np.float32)
                for name in ("goal", "obstacle", "neighbour", "composite")
            }
            assert {name: len(t) for name, t in terms.items()} == dict.fromkeys(terms, n)
            assert 0 <= vehicle.chosen < n
            # argmin of the float64 composite; after the cast to float32 it may tie with others
            assert terms["composite"][vehicle.chosen] == terms["composite"].min()
            np.testing.assert_allclose(
                terms["composite"],
                terms["goal"].astype(float) + terms["obstacle"] + terms["neighbour"],
                rtol=1e-5,
                atol=1e-5,
            )

    # arrived: within goal_tolerance of the own goal at this pose or before
    tolerance = log.world["goal_tolerance"]
    positions = log.positions()[:-1]
    distance = np.linalg.norm(positions - np.asarray(log.world["vehicle_target"]), axis=-1)
    near = distance <= tolerance if tolerance is not None else np.zeros_like(distance, bool)
    logged = np.array([[v.arrived for v in c.decoded.vehicles] for c in log.costs])
    np.testing.assert_array_equal(logged, np.logical_or.accumulate(near, axis=0))


def test_logged_terms_recomputed_from_the_metadata(any_log: Log) -> None:
    """Obstacle, goal and neighbour terms from troop.world and the logged poses alone."""
    log = any_log
    world = log.world
    positions = log.positions()
    previous = np.concatenate([positions[:1], positions[:-1]])
    predicted = 2 * positions - previous  # last position plus last displacement
    logged = {name: log.term(name) for name in ("goal", "obstacle", "neighbour")}

    first = expected_terms(world, positions[0], positions[0])
    np.testing.assert_allclose(logged["obstacle"][0], first["obstacle"], rtol=1e-5, atol=1e-6)

    for k in range(len(log.costs)):
        expected = expected_terms(world, positions[k], predicted[k])
        for name, values in expected.items():
            np.testing.assert_allclose(
                logged[name][k], values, rtol=1e-5, atol=1e-6, err_msg=f"{name} at step {k}"
            )


def test_obstacle_map_grid_matches_the_metadata(any_log: Log) -> None:
    log = any_log
    (message,) = log.messages["/world/obstacle_map"]
    grid = message.decoded
    lower, upper = np.asarray(log.world["workspace"], dtype=float)
    cols = grid.column_count
    assert grid.frame_id == "world"
    assert stamp_ns(grid.timestamp) == EPOCH_NS
    assert (grid.cell_stride, grid.row_stride) == (4, 4 * cols)
    assert [(f.name, f.offset, f.type) for f in grid.fields] == [("M_p", 0, 7)]  # 7: FLOAT32
    assert (grid.pose.position.x, grid.pose.position.y) == tuple(lower)
    assert len(grid.data) % grid.row_stride == 0
    rows = len(grid.data) // grid.row_stride
    size = (upper - lower) / np.array([cols, rows])
    assert (grid.cell_size.x, grid.cell_size.y) == pytest.approx(tuple(size))

    values = np.frombuffer(grid.data, dtype="<f4").reshape(rows, cols)  # row 0: lowest y
    xs = lower[0] + (np.arange(cols) + 0.5) * size[0]
    ys = lower[1] + (np.arange(rows) + 0.5) * size[1]
    centres = np.stack(np.meshgrid(xs, ys), axis=-1)
    expected = combine(obstacle_peaks(centres, log.world), log.world["obstacle_combine"])
    np.testing.assert_allclose(values, expected, rtol=1e-5, atol=1e-6)


def test_goal_and_obstacle_scenes_match_the_metadata(any_log: Log) -> None:
    log = any_log
    (goals,) = log.messages["/world/goals"]
    (obstacles,) = log.messages["/world/obstacles"]
    spheres = [
        (s.pose.position.x, s.pose.position.y)
        for entity in goals.decoded.entities
        for s in entity.spheres
    ]
    assert spheres == [tuple(g) for g in log.world["goals"]]
    centres, widths = log.world["obstacle_centres"], log.world["obstacle_widths"]
    assert len(obstacles.decoded.entities) == len(centres)
    for entity, centre, width in zip(obstacles.decoded.entities, centres, widths, strict=True):
        assert entity.frame_id == "world"
        assert {(c.pose.position.x, c.pose.position.y) for c in entity.cylinders} == {tuple(centre)}
        assert max(c.size.x for c in entity.cylinders) == pytest.approx(2 * width)
    for entity in [*goals.decoded.entities, *obstacles.decoded.entities]:
        assert entity.frame_id == "world"
        assert stamp_ns(entity.timestamp) == EPOCH_NS


def test_metadata_world_config_and_status(quick_log: Log) -> None:
    log = quick_log
    assert set(log.metadata) == {"troop.world", "troop.config", "troop.status"}
    config = log.config
    assert "hydra" not in config
    assert set(config) == {"seed", "scenario", "planner", "record"}
    assert config["seed"] == 3
    assert config["scenario"]["name"] == "two_groups"
    assert config["scenario"]["max_steps"] == 30
    assert config["planner"]["n_directions"] == 72
    assert log.status == {"status": "complete", "steps": 30, "reason": "max_steps"}
    world = log.world
    assert world["n_vehicles"] == 4
    assert world["vehicle_goal"] == config["scenario"]["vehicle_goal"]
    assert world["goals"] == config["scenario"]["goals"]
    assert len(world["obstacle_centres"]) == config["scenario"]["obstacles"]["count"]
    assert world["contour_radius"] == config["planner"]["contour_radius"]
    assert world["w_obstacle"] == config["planner"]["w_obstacle"]
    assert world["obstacle_combine"] == config["planner"]["obstacle_combine"] == "sum"
