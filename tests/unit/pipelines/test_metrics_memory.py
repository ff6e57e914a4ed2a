"""The metrics stage streams its log: its memory grows with the vehicles, not with the steps."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from support.hand_log import NO_OBSTACLES, hand_scenario, write_log

from pipelines.metrics import metrics
from troop.log_contract import LOG_FILE

VEHICLES = 40


def peak_of_metrics(folder: Path) -> int:
    """The largest number of bytes Python and numpy held at once while computing metrics."""
    tracemalloc.start()
    try:
        metrics(folder)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def drifting_log(folder: Path, steps: int) -> Path:
    """VEHICLES vehicles in a row, drifting 0.01 a step toward goals they never reach."""
    starts = np.stack([np.linspace(-15.0, 15.0, VEHICLES), np.full(VEHICLES, -15.0)], axis=1)
    targets = starts + np.array([0.0, 30.0])
    drift = np.arange(steps + 1)[:, None, None] * np.array([0.0, 0.01])
    return write_log(folder, hand_scenario(starts, targets, NO_OBSTACLES), starts + drift)


def without_its_end(folder: Path) -> Path:
    """The log as a killed run leaves it: no closing magic (salvaged, every chunk intact)."""
    log = folder / LOG_FILE
    log.write_bytes(log.read_bytes()[:-8])
    return folder


@pytest.mark.parametrize("cut", [False, True], ids=["finished", "salvaged"])
def test_a_log_twenty_times_longer_needs_far_less_than_twenty_times_the_memory(
    tmp_path: Path, cut: bool
) -> None:
    logs = [drifting_log(tmp_path / "short", 100), drifting_log(tmp_path / "long", 2000)]
    short, long = (peak_of_metrics(without_its_end(f) if cut else f) for f in logs)
    # what grows is one chunk of the log (about 1 MiB of records, decompressed and split: the
    # short log fills a tenth of one), the same at any length; read whole, it was 9 x
    assert long < 2 * short, (short, long)
