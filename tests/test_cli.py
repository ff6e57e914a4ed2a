"""End to end: the real `python -m troop.run` in a subprocess, its run folder and run.mcap.

Every run goes into a folder under tmp_path (`hydra.run.dir`) with cwd=tmp_path. run.mcap is read
back with the `mcap` reader and checked against what its metadata says, recomputed here from
scratch (not with troop's own functions).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections import defaultdict
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from omegaconf import OmegaConf

PROJECT = Path(__file__).resolve().parents[1]
EPOCH_NS = int(datetime(2000, 1, 1, tzinfo=UTC).timestamp()) * 10**9  # log time of step 0
QUICK = ("scenario=two_groups", "seed=3", "scenario.max_steps=30")
PASSINO = ("scenario=passino", "seed=3", "scenario.max_steps=50")
TOPICS = {
    "/vehicles/poses": "foxglove.PosesInFrame",
    "/vehicles/costs": "troop.CostVectors",
    "/world/obstacle_map": "foxglove.Grid",
    "/world/goals": "foxglove.SceneUpdate",
    "/world/obstacles": "foxglove.SceneUpdate",
}


# --- running the CLI ---------------------------------------------------------------------------


def clean_env(**extra: str) -> dict[str, str]:
    """The environment without settings that change Hydra's or Python's error output."""
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "PYTHONPATH")}
    env.update(extra)
    return env


def command(*overrides: str, run_dir: Path) -> list[str]:
    return [sys.executable, "-m", "troop.run", *overrides, f"hydra.run.dir={run_dir}"]


def troop(
    cwd: Path,
    *overrides: str,
    run_dir: Path | None = None,
    env: dict[str, str] | None = None,
    timeout: float = 120,
) -> subprocess.CompletedProcess[str]:
    """Run the CLI with `overrides` into `run_dir` (default cwd/run) from `cwd`."""
    return subprocess.run(
        command(*overrides, run_dir=run_dir or cwd / "run"),
        cwd=cwd,
        env=env or clean_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def output(result: subprocess.CompletedProcess[str]) -> str:
    return result.stdout + result.stderr


def assert_ok(result: subprocess.CompletedProcess[str]) -> None:
    assert result.returncode == 0, output(result)
    assert "Traceback" not in output(result)


def rerun_cli() -> str:
    found = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    assert found, "the `rerun` CLI (rerun-sdk, a test dependency) is not installed"
    return found


def file_bytes(folder: Path) -> dict[str, bytes]:
    """Every file below `folder` (relative name -> contents)."""
    return {
        str(path.relative_to(folder)): path.read_bytes()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


# --- reading run.mcap --------------------------------------------------------------------------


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


# --- shared runs -------------------------------------------------------------------------------


@dataclass
class Run:
    result: subprocess.CompletedProcess[str]
    folder: Path

    @property
    def mcap(self) -> Path:
        return self.folder / "run.mcap"

    def log(self) -> Log:
        return read_log(self.mcap)


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """two_groups, seed 3, 30 steps."""
    cwd = tmp_path_factory.mktemp("quick")
    return Run(troop(cwd, *QUICK), cwd / "run")


@pytest.fixture(scope="module")
def passino(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """Passino's single vehicle (max-combined obstacles, squared goal cost, clamp at start)."""
    cwd = tmp_path_factory.mktemp("passino")
    return Run(troop(cwd, *PASSINO), cwd / "run")


@pytest.fixture(scope="module")
def quick_log(quick: Run) -> Log:
    assert_ok(quick.result)
    return quick.log()


@pytest.fixture(scope="module", params=["two_groups", "passino"])
def any_log(request: pytest.FixtureRequest) -> Log:
    run: Run = request.getfixturevalue("quick" if request.param == "two_groups" else "passino")
    assert_ok(run.result)
    return run.log()


# --- 1. a normal run ---------------------------------------------------------------------------


def test_run_writes_its_folder_and_prints_a_summary(quick: Run, quick_log: Log) -> None:
    assert_ok(quick.result)
    for name in ("run.mcap", "timing.json", "run.log", ".hydra/config.yaml"):
        assert (quick.folder / name).is_file(), name

    out = quick.result.stdout
    steps = re.search(r"^steps: (\d+) \((.+)\)$", out, re.M)
    arrived = re.search(r"^arrived: (\d+) of (\d+) vehicles$", out, re.M)
    separation = re.search(r"^smallest separation: (\S+)$", out, re.M)
    assert steps and arrived and separation, out
    assert (int(steps[1]), steps[2]) == (30, "max_steps")
    assert int(arrived[2]) == 4
    assert len(re.findall(r"^  vehicle \d: ", out, re.M)) == 4
    assert steps[0] in (quick.folder / "run.log").read_text()

    # the summary agrees with the log: steps, and the smallest separation over all poses
    assert quick_log.status["steps"] == 30
    positions = quick_log.positions()
    gaps = np.linalg.norm(positions[:, :, None, :] - positions[:, None, :, :], axis=-1)
    gaps[:, np.arange(4), np.arange(4)] = np.inf
    assert float(separation[1]) == pytest.approx(gaps.min(), abs=5e-4)

    timing = json.loads((quick.folder / "timing.json").read_text())
    assert timing["steps"] == 30
    assert len(timing["planner_seconds"]) == 30
    assert all(s >= 0 for s in timing["planner_seconds"])


# --- 2. the MCAP -------------------------------------------------------------------------------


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


# --- 3. determinism ----------------------------------------------------------------------------


def test_same_seed_same_bytes_other_seed_other_bytes(quick: Run, tmp_path: Path) -> None:
    assert_ok(quick.result)
    again = troop(tmp_path, *QUICK, run_dir=tmp_path / "again")
    other = troop(tmp_path, *QUICK, "seed=4", run_dir=tmp_path / "other")
    assert_ok(again)
    assert_ok(other)
    assert (tmp_path / "again" / "run.mcap").read_bytes() == quick.mcap.read_bytes()
    assert (tmp_path / "other" / "run.mcap").read_bytes() != quick.mcap.read_bytes()
    assert read_log(tmp_path / "other" / "run.mcap").config["seed"] == 4


# --- 4. other readers --------------------------------------------------------------------------


def test_rerun_checks_and_converts_the_mcap(quick: Run, tmp_path: Path) -> None:
    assert_ok(quick.result)
    rerun = rerun_cli()
    check = subprocess.run(
        [rerun, "mcap", "check", str(quick.mcap)], capture_output=True, text=True, timeout=120
    )
    assert check.returncode == 0, output(check)
    for topic in TOPICS:
        assert re.search(rf"^ok\s+\d+\s+\d+\s+{re.escape(topic)}\s", check.stdout, re.M), topic

    rrd = tmp_path / "run.rrd"
    convert = subprocess.run(
        [rerun, "mcap", "convert", str(quick.mcap), "-o", str(rrd)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert convert.returncode == 0, output(convert)
    assert rrd.stat().st_size > 0
    verify = subprocess.run(
        [rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120
    )
    assert verify.returncode == 0, output(verify)


# --- 5. bad input ------------------------------------------------------------------------------

HYDRA, TROOP = 1, 2  # exit codes: Hydra's composition errors, troop's own checks

BAD_INPUT = [
    pytest.param(["seed=abc"], HYDRA, ["seed", "abc"], id="seed-not-int"),
    pytest.param(["planner.foo=1"], HYDRA, ["planner.foo"], id="unknown-key"),
    pytest.param(["+planner.foo=1"], TROOP, ["planner.foo", "unknown key"], id="added-key"),
    pytest.param(["scenario=nope"], HYDRA, ["scenario/nope", "two_groups"], id="no-scenario"),
    pytest.param(["planner.n_directions=2"], TROOP, ["planner.n_directions"], id="n-directions"),
    pytest.param(["planner.contour_radius=0"], TROOP, ["planner.contour_radius"], id="radius"),
    pytest.param(["scenario.step_range=[0.3,0.1]"], TROOP, ["scenario.step_range"], id="range"),
    pytest.param(
        ["scenario.starts=[[100,0],[0,0],[1,1],[2,2]]"], None, ["scenario.starts[0]"], id="outside"
    ),
    pytest.param(
        ["scenario.starts=[[100.0,0.0],[0.0,0.0],[1.0,1.0],[2.0,2.0]]"],
        TROOP,
        ["scenario.starts[0]", "inside the workspace", "[100.0, 0.0]"],
        id="outside-float",
    ),
    pytest.param(["scenario.vehicle_goal=[0,0,1]"], TROOP, ["scenario.vehicle_goal"], id="goals"),
    pytest.param(
        ["scenario.obstacles.count=60", "scenario.obstacles.gap=5"],
        TROOP,
        ["scenario.obstacles", "60"],
        id="no-room",
    ),
]


@pytest.mark.parametrize(("overrides", "code", "words"), BAD_INPUT)
def test_bad_input_is_one_clear_message(
    tmp_path: Path, overrides: list[str], code: int | None, words: list[str]
) -> None:
    result = troop(tmp_path, *overrides, "scenario.max_steps=5")
    assert result.returncode != 0, output(result)
    if code is not None:
        assert result.returncode == code, output(result)
    assert "Traceback" not in output(result)
    for word in words:
        assert word in result.stderr, result.stderr
    if code == TROOP:
        assert result.stderr.startswith("troop: error: ")
        assert result.stderr.count("\n") == 1, result.stderr  # one line
    assert not (tmp_path / "run" / "run.mcap").exists()
    assert not (tmp_path / "run" / "timing.json").exists()


def test_integer_coordinates_are_accepted(tmp_path: Path) -> None:
    """`[[-4, -12], ...]` means the same as `[[-4.0, -12.0], ...]` (as for step_range=[0,1])."""
    result = troop(
        tmp_path, "scenario.starts=[[-4,-12],[-1,-12],[1,-12],[4,-12]]", "scenario.max_steps=5"
    )
    assert_ok(result)
    assert read_log(tmp_path / "run" / "run.mcap").positions()[0].tolist() == [
        [-4.0, -12.0],
        [-1.0, -12.0],
        [1.0, -12.0],
        [4.0, -12.0],
    ]


# --- 6. never overwriting ----------------------------------------------------------------------


def test_a_used_run_folder_is_refused_and_left_as_it_was(tmp_path: Path) -> None:
    first = troop(tmp_path, "scenario.max_steps=5")
    assert_ok(first)
    before = file_bytes(tmp_path / "run")
    assert {"run.mcap", ".hydra/config.yaml", "timing.json"} <= set(before)

    second = troop(tmp_path, "scenario.max_steps=7", "seed=9")
    assert second.returncode != 0, output(second)
    assert "Traceback" not in output(second)
    assert "already holds run.mcap" in second.stderr
    assert "hydra.run.dir" in second.stderr
    assert file_bytes(tmp_path / "run") == before


def test_another_sweep_in_a_used_sweep_folder_leaves_the_first_runs_alone(tmp_path: Path) -> None:
    sweep = ["-m", "seed=1,2", "scenario.max_steps=3", f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    first = troop(tmp_path, *sweep)
    assert_ok(first)
    jobs = ("scenario.max_steps=3,seed=1", "scenario.max_steps=3,seed=2")
    before = {job: file_bytes(tmp_path / "sweep" / job) for job in jobs}
    assert all({"run.mcap", "run.json", ".hydra/config.yaml"} <= set(b) for b in before.values())

    second = troop(tmp_path, "-m", "seed=1,2", "scenario.max_steps=4", sweep[-1])
    assert_ok(second)
    assert {job: file_bytes(tmp_path / "sweep" / job) for job in jobs} == before
    assert (tmp_path / "sweep" / "scenario.max_steps=4,seed=2" / "run.json").exists()


# --- 7. interrupt ------------------------------------------------------------------------------

LONG = ("scenario=swarm", "scenario.layout.n_vehicles=200", "scenario.max_steps=100000")


def start_long_run(tmp_path: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        command(*LONG, run_dir=tmp_path / "run"),
        cwd=tmp_path,
        env=clean_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def interrupt(process: subprocess.Popen[str]) -> tuple[str, str]:
    process.send_signal(signal.SIGINT)
    try:
        return process.communicate(timeout=60)
    finally:
        process.kill()


@pytest.mark.parametrize("delay", [0.0, 0.15, 0.3])
def test_ctrl_c_finishes_the_mcap_marked_incomplete(tmp_path: Path, delay: float) -> None:
    """Ctrl-C `delay` s after run.mcap starts growing: a finished file, nothing lost in it."""
    mcap = tmp_path / "run" / "run.mcap"
    process = start_long_run(tmp_path)
    try:
        deadline, first = time.monotonic() + 60, None
        while first is None or mcap.stat().st_size <= first:
            assert process.poll() is None, "the long run ended before it was interrupted"
            assert time.monotonic() < deadline, "run.mcap did not appear and grow within 60 s"
            if first is None and mcap.exists():
                first = mcap.stat().st_size
            time.sleep(0.05)
        time.sleep(delay)
    except BaseException:
        process.kill()
        raise
    out, err = interrupt(process)

    assert process.returncode != 0, out + err
    assert "Traceback" not in out + err
    assert "interrupted" in err
    log = read_log(mcap)
    assert log.summary is not None
    assert log.status["status"] == "incomplete"
    assert log.status["reason"] == "KeyboardInterrupt"
    assert log.status["steps"] <= len(log.poses) <= log.status["steps"] + 1
    assert len(log.costs) == len(log.poses)
    channels = log.summary.channels.values()
    counts = log.summary.statistics.channel_message_counts
    assert {c.topic: counts[c.id] for c in channels if c.id in counts} == {
        topic: len(messages) for topic, messages in log.messages.items()
    }
    check = subprocess.run(
        [rerun_cli(), "mcap", "check", str(mcap)], capture_output=True, text=True, timeout=120
    )
    assert check.returncode == 0, output(check)


def test_ctrl_c_while_starting_is_quiet(tmp_path: Path) -> None:
    """Ctrl-C during the imports or composition: a message and a non-zero exit, no traceback."""
    process = start_long_run(tmp_path)
    time.sleep(0.4)
    out, err = interrupt(process)
    assert process.returncode != 0, out + err
    assert "Traceback" not in out + err
    assert "interrupted" in err
    mcap = tmp_path / "run" / "run.mcap"
    if mcap.exists():  # the run had already started: then it is finished and marked so
        assert read_log(mcap).status["status"] == "incomplete"


# --- 8. a user's own scenario ------------------------------------------------------------------


def test_own_scenario_from_config_dir(tmp_path: Path) -> None:
    shipped = (PROJECT / "conf" / "scenario" / "two_groups.yaml").read_text()
    mine = re.sub(r"^name: two_groups", "name: mine", shipped, flags=re.M)
    mine = re.sub(r"^max_steps: \d+", "max_steps: 20", mine, flags=re.M)
    assert mine.count("mine") == 1 and "max_steps: 20" in mine
    (tmp_path / "myconf" / "scenario").mkdir(parents=True)
    (tmp_path / "myconf" / "scenario" / "mine.yaml").write_text(mine)

    result = troop(tmp_path, "--config-dir", str(tmp_path / "myconf"), "scenario=mine")
    assert_ok(result)
    assert "steps: 20 (max_steps)" in result.stdout
    log = read_log(tmp_path / "run" / "run.mcap")
    assert log.config["scenario"]["name"] == "mine"
    assert log.status["steps"] == 20
    assert log.config["scenario"]["starts"] == [
        [-4.5, -12.0],
        [-1.5, -12.0],
        [1.5, -12.0],
        [4.5, -12.0],
    ]
    assert "name: mine" in (tmp_path / "run" / ".hydra" / "config.yaml").read_text()


def test_own_scenario_with_a_typo_names_the_key(tmp_path: Path) -> None:
    (tmp_path / "myconf" / "scenario").mkdir(parents=True)
    (tmp_path / "myconf" / "scenario" / "typo.yaml").write_text("name: typo\nn_agent: 3\n")
    result = troop(tmp_path, "--config-dir", str(tmp_path / "myconf"), "scenario=typo")
    assert result.returncode != 0
    assert "Traceback" not in output(result)
    assert "n_agent" in result.stderr
    assert not (tmp_path / "run" / "run.mcap").exists()


# --- 9. a normal (non-editable) install --------------------------------------------------------


@dataclass
class Installed:
    site: Path
    env: dict[str, str]
    elsewhere: Path


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    """The project built into a wheel and installed with --target (a copy, so no build/ here)."""
    root = tmp_path_factory.mktemp("install")
    source = root / "src"
    shutil.copytree(
        PROJECT,
        source,
        ignore=shutil.ignore_patterns(
            ".git", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", "outputs", ".venv"
        ),
    )
    wheels, site = root / "wheel", root / "site"
    pip("wheel", "--no-deps", "-w", str(wheels), str(source))
    (wheel,) = wheels.glob("troop-*.whl")
    pip("install", "--no-deps", "--target", str(site), str(wheel))
    elsewhere = root / "elsewhere"
    elsewhere.mkdir()
    return Installed(site, clean_env(PYTHONPATH=str(site)), elsewhere)


def pip(*args: str) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, output(done)


def installed_files(installed: Installed) -> dict[str, Any]:
    probe = (
        "import json, sys, troop, troop.conf, troop.run\n"
        "files = {n: getattr(m, '__file__', None) for n, m in sys.modules.items()\n"
        "         if n == 'troop' or n.startswith('troop.')}\n"
        "print(json.dumps({'troop': troop.__file__, 'path': list(troop.__path__),\n"
        "                  'modules': files, 'config_path': troop.run.config_path()}))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=installed.elsewhere,
        env=installed.env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert_ok(result)
    return json.loads(result.stdout)


@pytest.mark.slow
def test_installed_wheel_runs_with_its_own_configs(installed: Installed) -> None:
    run_dir = installed.elsewhere / "run"
    result = troop(
        installed.elsewhere,
        "scenario=passino",
        "scenario.max_steps=5",
        run_dir=run_dir,
        env=installed.env,
    )
    assert_ok(result)
    assert "steps: 5 (max_steps)" in result.stdout
    log = read_log(run_dir / "run.mcap")
    assert log.status == {"status": "complete", "steps": 5, "reason": "max_steps"}
    assert log.config["scenario"]["name"] == "passino"
    hydra_yaml = OmegaConf.load(run_dir / ".hydra" / "hydra.yaml")
    sources = {
        s.provider: f"{s.schema}://{s.path}" for s in hydra_yaml.hydra.runtime.config_sources
    }
    assert sources["main"] == "pkg://troop.conf"

    files = installed_files(installed)
    assert files["config_path"] == "pkg://troop.conf"
    site = installed.site.resolve()
    for name, file in files["modules"].items():
        if file is not None:
            assert Path(file).resolve().is_relative_to(site), (name, file)
    assert Path(files["modules"]["troop.conf"]).resolve().is_relative_to(site)


@pytest.mark.slow
def test_installed_troop_is_the_installed_package(installed: Installed) -> None:
    """`troop.__file__` is inside the install (not None: a namespace package would also pull
    modules from any other `troop/` folder on sys.path, such as the editable checkout)."""
    files = installed_files(installed)
    assert files["troop"] is not None, f"troop is a namespace package over {files['path']}"
    assert Path(files["troop"]).resolve().is_relative_to(installed.site.resolve())
    assert [Path(p).resolve() for p in files["path"]] == [(installed.site / "troop").resolve()]


# --- whose cost vectors are recorded -----------------------------------------------------------


def test_listed_vehicles_have_their_cost_vectors_logged(tmp_path: Path) -> None:
    result = troop(
        tmp_path,
        "scenario=swarm",
        "scenario.layout.n_vehicles=30",
        "scenario.max_steps=4",
        "record.rrd=false",
        "record.costs.vehicles=listed",
        "record.costs.listed=[29,2,11]",
    )
    assert_ok(result)
    log = read_log(tmp_path / "run" / "run.mcap")
    assert log.metadata["troop.world"]["cost_vehicles"] == [2, 11, 29]
    assert len(log.costs) == 4
    for message in log.costs:
        assert [v.vehicle for v in message.decoded.vehicles] == [2, 11, 29]
    assert all(len(message.decoded.poses) == 30 for message in log.poses)


def test_default_selection_keeps_large_troops_small(tmp_path: Path) -> None:
    result = troop(
        tmp_path, "scenario=swarm", "scenario.layout.n_vehicles=20", "scenario.max_steps=2"
    )
    assert_ok(result)
    log = read_log(tmp_path / "run" / "run.mcap")
    assert log.metadata["troop.world"]["cost_vehicles"] == list(range(8))
    assert [v.vehicle for v in log.costs[0].decoded.vehicles] == list(range(8))


def test_a_listed_vehicle_that_does_not_exist_is_refused(tmp_path: Path) -> None:
    result = troop(tmp_path, "record.costs.vehicles=listed", "record.costs.listed=[1,4]")
    assert result.returncode == 2
    assert "record.costs.listed[1]: expected a vehicle index below 4, got 4" in result.stderr
    assert "Traceback" not in output(result)
    assert not (tmp_path / "run" / "run.mcap").exists()


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("planner.contour_radius=inf", "planner.contour_radius"),
        ("planner.w_goal=inf", "planner.w_goal"),
        ("scenario.dt=inf", "scenario.dt"),
        ("record.map_cells=100000", "record.map_cells"),
        ("scenario.layout.n_vehicles=5", "scenario.layout.n_vehicles"),
        ("scenario.obstacles.region.lower=[-30,-30]", "scenario.obstacles.region"),
    ],
)
def test_more_bad_values_are_refused_in_one_line(tmp_path: Path, override: str, key: str) -> None:
    result = troop(tmp_path, override)
    assert result.returncode == 2, output(result)
    assert "Traceback" not in output(result)
    assert f"troop: error: {key}" in result.stderr
    assert not (tmp_path / "run" / "run.mcap").exists()
    assert not (tmp_path / "run" / "run.rrd").exists()


def test_recording_no_cost_vectors_works(tmp_path: Path) -> None:
    result = troop(tmp_path, "record.costs.first=0", "scenario.max_steps=5")
    assert_ok(result)
    log = read_log(tmp_path / "run" / "run.mcap")
    assert all(len(m.decoded.vehicles) == 0 for m in log.costs) and len(log.costs) == 5
