"""The metrics stage takes its poses in blocks (`VehicleTally.add_all`): every split of a log
into blocks gives the same metrics.json and vehicles.csv, bit for bit, as one pose a block (what
the stage computed pose by pose before)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.hand_log import NO_OBSTACLES, hand_scenario, write_log
from support.runs import composed, record

from pipelines import vehicle_metrics
from pipelines.metrics import metrics
from troop.core.world import Obstacles
from troop.log_contract import LOG_FILE, METRICS_FILE

RUNS = {  # each way a pose is read: sensing, moving obstacles, 3-D, no goal tolerance
    "unknown": ["scenario=unknown", "scenario.max_steps=80"],
    "moving": ["scenario=moving", "scenario.max_steps=80"],
    "aerial": ["scenario=aerial", "scenario.max_steps=60"],
    "passino": ["scenario=passino", "scenario.max_steps=150"],
}


def outputs_of(log: Path, folder: Path) -> tuple[bytes, bytes]:
    """metrics.json and vehicles.csv of a copy of `log` in `folder`."""
    folder.mkdir(parents=True)
    shutil.copy(log, folder / LOG_FILE)
    metrics(folder)
    return (folder / METRICS_FILE).read_bytes().replace(str(folder).encode(), b"RUN"), (
        folder / "vehicles.csv"
    ).read_bytes()


def split_alike(log: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, sizes: list[int]):
    """The outputs in blocks of each of `sizes` poses (1: one pose a block)."""
    found = []
    for size in sizes:
        monkeypatch.setattr(vehicle_metrics, "block_poses", lambda m, n, dims, size=size: size)
        found.append(outputs_of(log, tmp_path / f"blocks{size}_{len(found)}"))
    return found


@pytest.fixture(scope="module", params=sorted(RUNS))
def run_log(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp(request.param)
    record(*composed(*RUNS[request.param]), folder, mcap=True)
    return folder / LOG_FILE


def test_any_split_into_blocks_gives_the_same_bits(
    run_log: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sizes = [1, 3, 7, 50, 1 << 30]  # one pose a block, a few, many, the whole log at once
    first, *others = split_alike(run_log, tmp_path, monkeypatch, sizes)
    assert all(other == first for other in others)


def test_blocks_of_a_troop_past_all_pairs_use_the_tree_alike(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Nearest neighbours by a KD-tree (more than ALL_PAIRS vehicles), pose by pose inside a
    block: the same bits as one pose a block."""
    config, resolved = composed("scenario=two_groups", "scenario.max_steps=40")
    record(config, resolved, tmp_path / "run", mcap=True)
    monkeypatch.setattr(vehicle_metrics, "ALL_PAIRS", 2)
    first, other = split_alike(tmp_path / "run" / LOG_FILE, tmp_path, monkeypatch, [1, 1 << 30])
    assert first == other


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    vehicles=st.integers(1, 5),
    dims=st.sampled_from([2, 3]),
    steps=st.integers(1, 30),
    size=st.integers(1, 12),
)
def test_random_walks_in_any_blocks_give_the_same_bits(
    tmp_path_factory: pytest.TempPathFactory,
    seed: int,
    vehicles: int,
    dims: int,
    steps: int,
    size: int,
) -> None:
    """Random walks near their goals (arrivals at any pose, in contact, in obstacle cores):
    blocks of `size` poses equal one pose a block."""
    rng = np.random.default_rng(seed)
    starts = rng.uniform(-2, 2, (vehicles, dims))
    poses = starts + np.cumsum(rng.normal(0, 0.4, (steps + 1, vehicles, dims)), axis=0)
    poses[0] = starts
    obstacles = Obstacles(rng.uniform(-2, 2, (2, dims)), np.ones(2), rng.uniform(0.5, 1.5, 2))
    scenario = hand_scenario(starts, rng.uniform(-1, 1, (vehicles, dims)), obstacles)
    tmp_path = tmp_path_factory.mktemp("walk")
    log = write_log(tmp_path / "log", scenario, poses) / LOG_FILE
    with pytest.MonkeyPatch.context() as monkeypatch:
        first, other = split_alike(log, tmp_path, monkeypatch, [1, size])
    assert first == other


@pytest.mark.parametrize("size", [1, 2, 1 << 30], ids=["pose by pose", "two", "one block"])
def test_the_turn_into_the_arrival_pose_counts_and_none_after(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, size: int
) -> None:
    """x = 0, 1, 2, 3, 3 toward (3, 0) (tolerance 0.5: arrived at pose 3), headings 0, 0,
    pi/2, pi, 0: the turns pi/2 and pi/2 into poses 2 and 3 count, pi into pose 4 does not;
    mean heading change pi over the 3 steps before arrival."""
    monkeypatch.setattr(vehicle_metrics, "block_poses", lambda m, n, dims: size)
    xs = np.array([0.0, 1.0, 2.0, 3.0, 3.0])
    poses = np.stack([xs, np.zeros(5)], axis=1)[:, None, :]
    headings = np.array([0.0, 0.0, np.pi / 2, np.pi, 0.0])[:, None]
    scenario = hand_scenario(poses[0], np.array([[3.0, 0.0]]), NO_OBSTACLES)
    folder = write_log(tmp_path / "turns", scenario, poses, headings=headings)
    summary = metrics(folder)
    assert summary["mean_heading_change"] == pytest.approx(np.pi / 3)
    assert summary["mean_steps_to_arrive"] == 3.0


def test_a_block_is_one_to_block_poses_poses_its_temporaries_near_block_values() -> None:
    block_poses = vehicle_metrics.block_poses
    assert block_poses(1, 0, 2) == vehicle_metrics.BLOCK_POSES  # a lone vehicle: capped
    assert block_poses(4, 8, 2) == 1024  # two_groups: (4 x 8 gaps) x 2 = 64 values a pose
    assert block_poses(40, 0, 2) == 20  # 40 x 40 pairs x 2 a pose
    assert block_poses(10_000, 8, 2) == 1  # a large troop: a pose at a time
