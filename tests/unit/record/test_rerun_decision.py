"""troop.record.rerun with a planner without a contour (`planner=khatib`, decision kind
`potential`): no contour, an arrow of -grad U at each cost vehicle, bar charts over the entries
and each term's U over the steps."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from support.rrd import entities, read, read_bars, read_scalars, static_rows, verify
from support.runs import Run, composed, record

from troop.log_contract import RECORDING_FILE, TERMS
from troop.record.rerun.decision import (
    DECISION_ARROW,
    VELOCITY_STEPS,
    chosen_values,
    decision_arrows,
)


@pytest.fixture(scope="module")
def khatib(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """Khatib's field on two_groups, seed 3, to step 150: vehicle 3 arrives at 114."""
    config, resolved = composed(
        "planner=khatib", "seed=3", "scenario.max_steps=150", "record.block_steps=16"
    )
    return record(config, resolved, tmp_path_factory.mktemp("khatib"), rrd=True)


def rrd(run: Run) -> Path:
    assert run.folder is not None
    return run.folder / RECORDING_FILE


def test_it_verifies_with_decision_arrows_and_no_contour(khatib: Run) -> None:
    path = rrd(khatib)
    verify(path)
    drawn = entities(path)
    assert not any(entity.startswith("/world/contour") for entity in drawn)
    assert {f"/world/decision/{i}/descent" for i in range(4)} <= drawn


def test_the_arrow_is_the_descent_direction_until_arrival(khatib: Run) -> None:
    costs, arrived = khatib.kept.costs, khatib.kept.arrived
    length = DECISION_ARROW * 30.0  # the workspace is 30 wide
    cleared = 0
    for i in range(4):
        steps, arrows = read(rrd(khatib), f"/world/decision/{i}/descent", "Arrows2D:vectors")
        assert steps.tolist() == list(range(len(costs)))
        for k, arrow in enumerate(arrows):
            if arrived[k, i]:
                assert len(arrow) == 0
                cleared += 1
                continue
            descent = -costs[k].composite[i, 1:]
            (vector,) = arrow.as_py()
            np.testing.assert_allclose(
                vector, length * descent / np.linalg.norm(descent), atol=1e-5
            )
    assert cleared > 0  # vehicle 3 arrived before the end


def test_the_bars_are_the_entries_and_the_lines_each_terms_potential(khatib: Run) -> None:
    costs = khatib.kept.costs
    for term in TERMS:
        (style,) = static_rows(rrd(khatib), f"/costs/1/{term}")
        assert style["BarChart:abscissa"][0]["buffer"] == [0.0, 1.0, 2.0]  # the entry index
        _, bars = read_bars(rrd(khatib), f"/costs/1/{term}")
        expected = np.array([getattr(c, term)[1] for c in costs], dtype=np.float32)
        np.testing.assert_array_equal(bars, expected)  # U, dU/dx, dU/dy
        _, lines = read_scalars(rrd(khatib), f"/chosen/1/{term}")
        np.testing.assert_allclose(lines, expected[:, 0], rtol=1e-6)


def test_a_velocity_decision_draws_the_preferred_and_chosen_velocities(khatib: Run) -> None:
    """Kind `velocity` (entries vx, vy): arrows of 10 dt v, lines of the speeds."""
    header = replace(
        khatib.header, planner_metadata={"decision": {"kind": "velocity", "entries": ["vx", "vy"]}}
    )
    costs = np.zeros((2, 4, 1, 2))  # (s, terms, c, L)
    costs[:, TERMS.index("goal"), 0] = [[3.0, 4.0], [0.0, 1.0]]
    costs[:, TERMS.index("composite"), 0] = [[0.0, -2.0], [6.0, 8.0]]
    (preferred, goal), (chosen, composite) = decision_arrows(header, costs)
    assert (preferred, chosen) == ("preferred", "chosen")
    scale = VELOCITY_STEPS * khatib.scenario.dt
    np.testing.assert_allclose(goal[:, 0], scale * np.array([[3.0, 4.0], [0.0, 1.0]]))
    np.testing.assert_allclose(composite[:, 0], scale * np.array([[0.0, -2.0], [6.0, 8.0]]))
    speeds = chosen_values(header, costs, np.zeros((2, 1), dtype=int))
    np.testing.assert_allclose(speeds[:, TERMS.index("goal"), 0], [5.0, 1.0])
    np.testing.assert_allclose(speeds[:, TERMS.index("composite"), 0], [2.0, 10.0])
