"""A log cut short (SIGKILL, a power cut, a full disk) read up to its last intact chunk, its
metrics marked incomplete, its run listed as incomplete by the aggregate, and recovered into a
valid file; a log finished before its first pose is incomplete, not "not a troop run log"."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from support.hand_log import CONFIG, NO_OBSTACLES, hand_header, hand_scenario, moving, write_log
from support.mcap_log import first_chunk_offset, read_log

from pipelines.aggregate import aggregate
from pipelines.metrics import metrics
from pipelines.read import IncompleteLog, LogError, read_run
from pipelines.recover import RECOVERED, recover
from troop.config.schema import SensingConfig, SensingMemory
from troop.core.world import Obstacles
from troop.log_contract import LOG_FILE
from troop.record.mcap.recorder import CHUNK_STEPS, McapRecorder
from troop.record.recorder import RunOutcome

STEPS = 2500  # one vehicle, 8 directions: a few bytes a step, chunks of CHUNK_STEPS steps


@pytest.fixture(scope="module")
def long_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished log of STEPS steps (read only: tests cut copies of it)."""
    tmp_path = tmp_path_factory.mktemp("salvage")
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[19.0, 19.0]]), NO_OBSTACLES)
    poses = np.linspace([0.0, 0.0], [9.0, 9.0], STEPS + 1)[:, None, :]
    return write_log(tmp_path / "long", scenario, poses) / LOG_FILE


@pytest.fixture(scope="module")
def world_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """As long_log, with an obstacle moving beside the vehicle's path and sensed within 3 of it
    (own memory): its poses and the sensing are written before each pose."""
    tmp_path = tmp_path_factory.mktemp("salvage_world")
    obstacles = Obstacles(np.array([[0.0, 9.0]]), np.ones(1), np.ones(1))
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[19.0, 19.0]]), obstacles)
    poses = np.linspace([0.0, 0.0], [9.0, 9.0], STEPS + 1)[:, None, :]
    track = np.linspace([0.0, 9.0], [9.0, 0.0], STEPS + 1)[:, None, :]
    sensing = SensingConfig(3.0, SensingMemory.own, None, 0.0, 2.0)
    folder = write_log(tmp_path / "world", moving(scenario, track), poses, sensing=sensing)
    return folder / LOG_FILE


def cut(log: Path, size: int, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / LOG_FILE).write_bytes(log.read_bytes()[:size])
    return folder / LOG_FILE


def test_a_chunk_holds_at_most_chunk_steps_steps(long_log: Path) -> None:
    chunks = read_log(long_log).summary.chunk_indexes
    steps = [round((c.message_end_time - c.message_start_time) / 0.1e9) + 1 for c in chunks]
    assert steps == [CHUNK_STEPS, CHUNK_STEPS, STEPS + 1 - 2 * CHUNK_STEPS]


def test_each_chunk_is_on_the_disk_once_written(
    long_log: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """fsync after every chunk (a power cut loses at most the chunk being filled) and at close."""
    synced: list[int] = []
    fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(os.fstat(fd).st_size), fsync(fd)))
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[19.0, 19.0]]), NO_OBSTACLES)
    poses = np.linspace([0.0, 0.0], [9.0, 9.0], STEPS + 1)[:, None, :]
    log = write_log(tmp_path / "synced", scenario, poses) / LOG_FILE
    chunks = read_log(log).summary.chunk_indexes
    ends = [c.chunk_start_offset + c.chunk_length + c.message_index_length for c in chunks]
    assert synced == [ends[0], ends[1], log.stat().st_size]  # the third chunk: written at close


def test_a_log_cut_in_its_third_chunk_is_salvaged_up_to_the_second(
    long_log: Path, tmp_path: Path
) -> None:
    full = read_run(long_log)
    chunks = read_log(long_log).summary.chunk_indexes
    end = chunks[2].chunk_start_offset + chunks[2].chunk_length // 2
    log = read_run(cut(long_log, end, tmp_path / "cut"))
    k = 2 * CHUNK_STEPS - 1
    assert not log.complete and log.status == "incomplete"
    assert log.reason == f"truncated at step {k} (salvaged {k} steps)"
    assert log.steps == k
    np.testing.assert_array_equal(log.positions, full.positions[: k + 1])
    np.testing.assert_array_equal(log.costs["composite"], full.costs["composite"][: k + 1])
    assert log.world == full.world and log.config == full.config
    summary = metrics(log.path.parent)
    assert summary["status"] == "incomplete" and summary["reason"] == log.reason
    assert summary["steps"] == k


def test_every_cut_of_a_log_is_salvaged_or_one_clear_error_never_complete(
    long_log: Path, tmp_path: Path
) -> None:
    size = long_log.stat().st_size
    chunks = read_log(long_log).summary.chunk_indexes
    edges = [c.chunk_start_offset + d for c in chunks for d in (-1, 0, 1, c.chunk_length)]
    sizes = sorted({*range(0, size, size // 40), *edges, size - 1})
    salvaged = set()
    for i, at in enumerate(sizes):
        try:
            log = read_run(cut(long_log, at, tmp_path / str(i)))
        except LogError as error:
            assert str(tmp_path / str(i)) in str(error)
            assert at < chunks[0].chunk_start_offset + chunks[0].chunk_length
            continue
        assert not log.complete and log.reason.startswith("truncated at step")
        salvaged.add(log.steps)
    assert salvaged == {CHUNK_STEPS - 1, 2 * CHUNK_STEPS - 1, STEPS}  # STEPS: the summary cut


def test_every_cut_of_a_world_log_holds_each_salvaged_pose_whole(
    world_log: Path, tmp_path: Path
) -> None:
    """A salvaged pose comes with its obstacles' poses and its sensing, as the full log has it."""
    full = read_run(world_log)
    assert full.obstacle_poses is not None and full.sensing is not None
    assert full.sensing.in_range.any() and not full.sensing.in_range.all()
    size = world_log.stat().st_size
    chunks = read_log(world_log).summary.chunk_indexes
    edges = [c.chunk_start_offset + d for c in chunks for d in (-1, 0, 1, c.chunk_length)]
    salvaged = set()
    for i, at in enumerate(sorted({*range(0, size, size // 20), *edges})):
        try:
            log = read_run(cut(world_log, at, tmp_path / str(i)))
        except LogError:
            continue
        poses = log.steps + 1
        assert log.obstacle_poses is not None and log.sensing is not None
        np.testing.assert_array_equal(log.obstacle_poses, full.obstacle_poses[:poses])
        for mask in ("in_range", "known"):
            np.testing.assert_array_equal(
                getattr(log.sensing, mask), getattr(full.sensing, mask)[:poses]
            )
        np.testing.assert_array_equal(log.sensing.widths, full.sensing.widths[:poses])
        salvaged.add(log.steps)
    assert {CHUNK_STEPS - 1, 2 * CHUNK_STEPS - 1} <= salvaged


def test_the_aggregate_lists_a_salvaged_run_as_incomplete(long_log: Path, tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    cut(long_log, long_log.stat().st_size * 2 // 3, sweep / "killed")
    write_log(
        sweep / "finished",
        hand_scenario(np.array([[0.0, 0.0]]), np.array([[3.0, 0.0]]), NO_OBSTACLES),
        np.array([[[0.0, 0.0]], [[1.0, 0.0]]]),
    )
    runs, summary = aggregate([sweep])
    row = runs.set_index(runs["run"].map(lambda r: Path(r).name)).loc["killed"]
    assert row["status"] == "incomplete"
    assert row["reason"] == "truncated at step 1999 (salvaged 1999 steps)"
    assert summary.loc[0, "incomplete"] == 1 and summary.loc[0, "complete"] == 1


def test_a_log_finished_before_its_first_pose_is_incomplete(tmp_path: Path) -> None:
    """As a signal held while the recorders start leaves it: started, then closed at once."""
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[3.0, 0.0]]), NO_OBSTACLES)
    recorder = McapRecorder(tmp_path / "early" / LOG_FILE)
    (tmp_path / "early").mkdir()
    recorder.start(hand_header(scenario, CONFIG, 8))
    recorder.close(RunOutcome(complete=False, steps=0, reason="SIGTERM"))
    with pytest.raises(IncompleteLog, match="incomplete: interrupted before the first step"):
        read_run(tmp_path / "early")
    runs, _ = aggregate([tmp_path / "early"])
    assert runs.loc[0, "status"] == "incomplete"
    assert "interrupted before the first step (SIGTERM)" in runs.loc[0, "reason"]
    assert "not a troop run" not in runs.loc[0, "reason"]


def test_recover_writes_a_valid_log_of_what_survives(long_log: Path, tmp_path: Path) -> None:
    killed = cut(long_log, long_log.stat().st_size * 2 // 3, tmp_path / "killed")
    before = killed.read_bytes()
    line = recover(killed.parent)
    out = killed.with_name(RECOVERED)
    assert line == f"{killed}: truncated at step 1999 (salvaged 1999 steps); wrote {out}"
    assert killed.read_bytes() == before  # the log itself is left as it was
    recovered, salvaged = read_log(out), read_run(killed)
    assert recovered.summary is not None
    assert recovered.status == {
        "status": "incomplete",
        "steps": 1999,
        "reason": "truncated at step 1999 (salvaged 1999 steps)",
    }
    again = read_run(out)
    np.testing.assert_array_equal(again.positions, salvaged.positions)
    assert again.world == salvaged.world and again.config == salvaged.config
    stamp = out.stat().st_mtime_ns
    with pytest.raises(LogError, match="exists already"):
        recover(killed.parent)
    assert out.stat().st_mtime_ns == stamp
    with pytest.raises(LogError, match="would replace the log itself"):
        recover(killed, killed)
    assert "nothing to recover" in recover(long_log)
    assert sorted(p.name for p in killed.parent.iterdir()) == sorted([RECOVERED, LOG_FILE])


def test_a_cut_before_the_first_chunk_has_nothing_to_recover(
    long_log: Path, tmp_path: Path
) -> None:
    data = long_log.read_bytes()
    early = cut(long_log, first_chunk_offset(data) + 100, tmp_path / "early")
    with pytest.raises(LogError, match="truncated before the first step"):
        read_run(early)
    with pytest.raises(LogError, match="nothing to recover"):
        recover(early)
    assert [p.name for p in early.parent.iterdir()] == [LOG_FILE]
