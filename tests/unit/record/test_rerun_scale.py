"""A large troop's run.rrd (`troop.record.rerun.scale`): the vehicles at every k-th step and the
final pose, trails of every j-th vehicle joining the drawn poses, cost vectors at every step;
`record.every` is logged only when it is set."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from support.rrd import read, read_bars, read_points, step_chunks, step_rows, verify
from support.runs import Run, composed, record

from troop.config.schema import without_options_off
from troop.errors import UserError
from troop.log_contract import RECORDING_FILE
from troop.record.rerun.recorder import RerunRecorder
from troop.record.rerun.scale import (
    BLOCK_BYTES,
    block_full,
    block_steps_bound,
    pose_every,
    stride,
    trailed,
)


@pytest.fixture(scope="module")
def every_3(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """two_groups seed 3 to the end (220 steps), the vehicles drawn every 3rd step, blocks of 13:
    K+1 = 221 = 17 x 13, so the final pose (not a 3rd) is sent with a full block, before close."""
    config, resolved = composed("seed=3", "record.every=3", "record.block_steps=13")
    return record(config, resolved, tmp_path_factory.mktemp("every"), rrd=True)


def test_troops_up_to_a_thousand_keep_every_step_and_every_trail() -> None:
    assert [stride(m) for m in (1, 4, 1000, 1001, 10000, 10001)] == [1, 1, 1, 2, 10, 11]
    assert pose_every(None, 4) == 1 and pose_every(None, 10000) == 10
    assert pose_every(3, 10000) == 3  # record.every, when set, whatever the troop
    assert trailed(4).tolist() == [0, 1, 2, 3]
    assert trailed(10000).tolist() == list(range(0, 10000, 10))


def test_the_vehicles_every_kth_step_and_at_the_final_pose(every_3: Run) -> None:
    assert every_3.folder is not None
    path = every_3.folder / RECORDING_FILE
    verify(path)
    K = every_3.tally.steps
    assert K == 220
    drawn = [*range(0, K + 1, 3), K]  # 220 is not a multiple of 3: the final pose too
    fed = every_3.kept.positions.astype(np.float32)
    steps, positions = read_points(path, "/world/vehicles", "Points2D:positions")
    assert steps.tolist() == drawn
    np.testing.assert_array_equal(positions, fed[drawn])
    trail_steps, strips = read(path, "/world/trails", "LineStrips2D:strips")
    assert trail_steps.tolist() == drawn[1:]
    for row, (before, k) in enumerate(pairwise(drawn)):
        segments = np.array(strips[row].as_py(), dtype=np.float32)  # (m, 2, 2)
        np.testing.assert_array_equal(segments[:, 0], fed[before])
        np.testing.assert_array_equal(segments[:, 1], fed[k])
    bar_steps, _ = read_bars(path, "/costs/0/composite")
    assert bar_steps.tolist() == list(range(K))  # the cost vectors at every step


def test_record_every_is_logged_only_when_set() -> None:
    _, derived = composed("seed=3")
    _, every = composed("seed=3", "record.every=3")
    assert "every" not in without_options_off(derived)["record"]
    assert without_options_off(every)["record"]["every"] == 3


def test_a_bad_every_is_refused() -> None:
    with pytest.raises(UserError, match=r"record\.every"):
        composed("record.every=0")


def test_a_block_takes_block_steps_then_fills_up_to_block_bytes() -> None:
    assert not block_full(49, 10**9, 50, BLOCK_BYTES)  # never fewer than block_steps
    assert not block_full(50, BLOCK_BYTES - 1, 50, BLOCK_BYTES)
    assert block_full(50, BLOCK_BYTES, 50, BLOCK_BYTES)
    assert block_full(7, 0, 7, 0)  # 0 bytes (a live viewer): exactly block_steps
    assert block_steps_bound(50, 2**20, 8 * 2**20) == 50  # 8 steps fill it: block_steps rule
    assert block_steps_bound(50, 1000, 8 * 2**20) == 8389  # ceil(8 MiB / 1000 B)
    assert block_steps_bound(7, 1000, 0) == 7


def test_a_file_alone_takes_a_small_troops_run_in_one_block_and_holds_the_same(
    tmp_path: Path,
) -> None:
    config, resolved = composed("seed=3", "record.block_steps=7")
    filled = record(config, resolved, tmp_path / "filled", rrd=True, block_bytes=BLOCK_BYTES)
    exact = record(config, resolved, tmp_path / "exact", rrd=True)
    assert filled.folder is not None and exact.folder is not None
    files = filled.folder / RECORDING_FILE, exact.folder / RECORDING_FILE
    verify(files[0])
    # 221 poses of 4 vehicles and 4 cost vectors of 72 (about 4.7 kB a step) < BLOCK_BYTES
    assert [step_chunks(f, "/world/vehicles") for f in files] == [1, 32]  # 221 = 31 x 7 + 4
    assert [step_chunks(f, "/costs/0/composite") for f in files] == [1, 32]  # the last: 3
    assert step_rows(files[0]) == step_rows(files[1])


@pytest.mark.parametrize(
    "overrides",
    [
        ("scenario=moving", "seed=3", "scenario.max_steps=60"),  # the moving layer
        ("scenario=unknown", "seed=1", "scenario.max_steps=60"),  # sensing and known layers
        ("seed=3", "record.every=3", "scenario.max_steps=100"),  # the final pose drawn apart
    ],
)
def test_blocks_filled_by_bytes_hold_what_exact_blocks_hold_with_every_layer(
    tmp_path: Path, overrides: tuple[str, ...]
) -> None:
    """Blocks filled up to a small size (2 or 3 of them here) hold what blocks of 7 hold."""
    config, resolved = composed(*overrides, "record.block_steps=7")
    held = record(config, resolved, tmp_path / "held", rrd=True, block_bytes=200_000)
    exact = record(config, resolved, tmp_path / "exact", rrd=True)
    assert held.folder is not None and exact.folder is not None
    files = held.folder / RECORDING_FILE, exact.folder / RECORDING_FILE
    blocks = [step_chunks(f, "/separation/min") for f in files]
    assert 1 < blocks[0] < blocks[1]
    assert step_rows(files[0]) == step_rows(files[1])


def test_a_block_counts_what_the_layers_keep(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """unknown's range layer keeps each step's (m, n) in-range mask and (n, 2) centres: they
    count toward the block's bytes beside the poses and costs (and so do the known layer's)."""
    config, resolved = composed("scenario=unknown", "seed=1", "scenario.max_steps=20")
    sent: list[tuple[int, int, int]] = []
    send_block = RerunRecorder.send_block

    def spied(self: RerunRecorder) -> None:
        sent.append((len(self.pending), self.held, sum(p.nbytes for p in self.pending)))
        send_block(self)

    monkeypatch.setattr(RerunRecorder, "send_block", spied)
    run = record(config, resolved, tmp_path, rrd=True, block_bytes=2**40)
    steps, held, own = sent[0]  # the one block, at close
    m, n = run.scenario.n_vehicles, len(run.header.scenario.world.obstacles)
    assert steps == 21 and held - own >= steps * (m * n + 16 * n)
