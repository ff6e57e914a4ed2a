"""troop.core.objective: the tuning objective is success first, then mean path ratio, exactly."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from troop.core.judge import Verdict
from troop.core.objective import objective, score


def verdict(success: bool, ratio: float) -> Verdict:
    """A run's verdict: every vehicle arrived (without contacts and cores, if `success`)."""
    return Verdict(
        arrived=True,
        min_separation=2.0,
        contacts=0 if success else 1,
        min_core_clearance=3.0,
        core_entries=0,
        parked_core_entries=0,
        mean_path_ratio=ratio,
    )


def test_one_more_success_beats_any_path_and_equal_successes_go_by_path() -> None:
    # 2 scenarios x 2 seeds: R = 4, a success step of 1/4
    straighter = score([[verdict(True, 1.0), verdict(False, 1.0)], [verdict(False, 1.0)] * 2])
    luckier = score([[verdict(True, 1e12), verdict(True, 1e12)], [verdict(False, 1e12)] * 2])
    assert (straighter.success, luckier.success) == (0.25, 0.5)
    assert luckier.objective > straighter.objective
    shorter = score([[verdict(True, 1.1), verdict(True, 1.1)], [verdict(False, 1.1)] * 2])
    assert shorter.success == luckier.success and shorter.objective > luckier.objective


def test_score_of_hand_made_verdicts() -> None:
    # scenario 0: ratios 1.2 and nan (no vehicle arrived: left out) -> 1.2; scenario 1: 1.0 and
    # 1.6 -> 1.3; r = 1.25, 2 successes of 4 runs
    nobody = Verdict(False, 2.0, 0, 3.0, 0, 0, math.nan)
    trial = score([[verdict(True, 1.2), nobody], [verdict(True, 1.0), verdict(False, 1.6)]])
    assert (trial.success, trial.runs) == (0.5, 4)
    assert trial.path_ratio == pytest.approx(1.25)
    assert trial.objective == pytest.approx(0.5 - (1.25 / 2.25) / 8)
    none_arrived = score([[nobody, nobody]])
    assert none_arrived.path_ratio == math.inf
    assert none_arrived.objective == -1 / 4  # 0 successes, the largest path term 1/(2R)


ratios = st.one_of(st.floats(0.0, 1e12), st.just(math.inf))


@settings(max_examples=300, derandomize=True, database=None)
@given(st.integers(1, 10_000), st.data(), ratios, ratios)
def test_the_objective_orders_trials_lexicographically(
    runs: int, data: st.DataObject, r1: float, r2: float
) -> None:
    k1, k2 = (data.draw(st.integers(0, runs)) for _ in range(2))
    j1, j2 = objective(k1, runs, r1), objective(k2, runs, r2)
    if k1 != k2:
        assert (j1 > j2) == (k1 > k2)  # strictly, whatever the paths
    elif r1 < r2:
        assert j1 >= j2  # (equal only for ratios too close, or too large, to tell apart)
