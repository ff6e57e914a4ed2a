"""pipelines.sweep_figure: a metric of an aggregate table against a swept parameter, from a
hand-built table: the summaries (rates with 95% Wilson intervals, means with 95% t intervals,
failed runs left out) and the figure drawn from them. (`python -m pipelines.figures --table`
is an end-to-end test.)"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes
from matplotlib.container import ErrorbarContainer
from scipy import stats
from support.tables import sweep_table

from pipelines.stats import wilson
from pipelines.sweep_figure import TableError, complete_rows, summarise, sweep_figure

BY = "planner.n_directions"


def by_hand_wilson(p: float, n: int) -> tuple[float, float]:
    """Wilson 95% interval by hand: centre (p + z^2/2n) / (1 + z^2/n)."""
    z = stats.norm.ppf(0.975)
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    return centre - half, centre + half


def by_hand_t(values: np.ndarray) -> tuple[float, float]:
    half = stats.t.ppf(0.975, len(values) - 1) * values.std(ddof=1) / np.sqrt(len(values))
    return values.mean() - half, values.mean() + half


# --- the summaries ------------------------------------------------------------------------------


def test_rate_with_wilson_interval_ignores_failed_runs() -> None:
    table = sweep_table()
    rows, boolean = complete_rows(table, "success", BY, Path("t"))
    assert boolean
    summary = summarise(rows, "success", BY, boolean)
    assert list(summary.index) == [8, 72]
    assert list(summary["n"]) == [5, 5]
    assert summary["mean"].tolist() == [0.4, 1.0]
    # Wilson 95% interval of 2 of 5, by hand
    low, high = by_hand_wilson(0.4, 5)
    assert summary["low"].iloc[0] == pytest.approx(low)
    assert summary["high"].iloc[0] == pytest.approx(high)
    assert summary["high"].iloc[1] == pytest.approx(1.0)  # 5 of 5: the upper end is 1
    low, high = wilson(np.array([0.0]), np.array([10.0]))
    assert low[0] == pytest.approx(0.0, abs=1e-12) and high[0] == pytest.approx(0.2775, abs=1e-4)


def test_wilson_interval_holds_the_rate_exactly() -> None:
    """0 of n starts at 0 and n of n ends at 1 exactly (rounding once gave 1 - 1e-16 for 10 of
    10: a negative error bar, which matplotlib refuses); NaN stays NaN where n = 0."""
    n = np.arange(1.0, 200.0)
    for hits in (np.zeros_like(n), n, np.floor(n / 3)):
        low, high = wilson(hits, n)
        assert (low <= hits / n).all() and (hits / n <= high).all()
    assert wilson(0.0, 3.0)[0] == 0.0 and wilson(10.0, 10.0)[1] == 1.0
    assert np.isnan(wilson(0.0, 0.0)).all()


def test_mean_with_t_interval() -> None:
    rows, boolean = complete_rows(sweep_table(), "makespan", BY, Path("t"))
    assert not boolean
    summary = summarise(rows, "makespan", BY, boolean)
    values = 100 + 10 * np.arange(5) + 8.0
    low, high = by_hand_t(values)
    assert summary["mean"].iloc[0] == pytest.approx(values.mean())
    assert summary["low"].iloc[0] == pytest.approx(low)
    assert summary["high"].iloc[0] == pytest.approx(high)


@pytest.mark.parametrize(
    ("metric", "by", "words"),
    [
        ("success", "planner.no_such_key", ["no column 'planner.no_such_key'", "columns:"]),
        ("no_such_metric", BY, ["no column 'no_such_metric'"]),
        ("reason", BY, ["'reason'", "not boolean or numeric"]),
    ],
)
def test_a_table_that_cannot_give_the_rows_is_a_table_error(
    metric: str, by: str, words: list[str]
) -> None:
    with pytest.raises(TableError, match=r"^runs\.parquet: ") as error:
        complete_rows(sweep_table(), metric, by, Path("runs.parquet"))
    for word in words:
        assert word in str(error.value)


def test_a_table_without_complete_runs_is_a_table_error() -> None:
    failed = sweep_table().assign(status="failed")
    with pytest.raises(TableError, match="no complete run with a value of 'success'"):
        complete_rows(failed, "success", BY, Path("t"))


# --- the figure ---------------------------------------------------------------------------------


def errorbars(ax: Axes) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The one errorbar series of `ax`: x, y and each point's (low, high) from its bar and its
    caps."""
    (container,) = ax.containers
    assert isinstance(container, ErrorbarContainer)
    data, caps, (bars,) = container.lines
    x, y = np.asarray(data.get_xdata(), float), np.asarray(data.get_ydata(), float)
    segments = np.array(bars.get_segments())  # (points, 2, 2): (x, low) to (x, high)
    np.testing.assert_allclose(segments[:, 0, 0], x)
    np.testing.assert_allclose(segments[:, 1, 0], x)
    lower, upper = caps
    np.testing.assert_allclose(lower.get_ydata(), segments[:, 0, 1])
    np.testing.assert_allclose(upper.get_ydata(), segments[:, 1, 1])
    return x, y, segments[:, 0, 1], segments[:, 1, 1]


def ticks(ax: Axes) -> list[str]:
    return [label.get_text() for label in ax.get_xticklabels()]


def test_sweep_figure_of_a_rate_one_point_per_swept_value() -> None:
    rows, boolean = complete_rows(sweep_table(), "success", BY, Path("t"))
    fig = sweep_figure(rows, "success", BY, boolean, "10 complete runs")
    (ax,) = fig.axes
    assert ax.get_title() == (
        "success by planner.n_directions: rate with 95% Wilson interval\n10 complete runs"
    )
    assert ax.get_xlabel() == "planner.n_directions (n = runs per value)"
    assert ax.get_ylabel() == "success (rate)"
    x, y, low, high = errorbars(ax)
    assert x.tolist() == [8.0, 72.0]  # the failed run's 999 is not drawn
    assert y.tolist() == [0.4, 1.0]
    expected = [by_hand_wilson(0.4, 5), by_hand_wilson(1.0, 5)]
    np.testing.assert_allclose(np.column_stack([low, high]), expected)
    assert ticks(ax) == ["8\nn=5", "72\nn=5"]
    assert ax.get_ylim() == pytest.approx((-0.03, 1.03))
    assert len(ax.lines) == 3  # the data line and the two caps: nothing else drawn


def test_sweep_figure_of_a_mean_with_t_intervals() -> None:
    table = sweep_table()
    table.loc[table["seed"] == 4, "status"] = "incomplete"  # counted out: 4 runs per value
    rows, boolean = complete_rows(table, "makespan", BY, Path("t"))
    fig = sweep_figure(rows, "makespan", BY, boolean, "8 complete runs")
    (ax,) = fig.axes
    assert ax.get_title() == (
        "makespan by planner.n_directions: mean with 95% t interval\n8 complete runs"
    )
    assert ax.get_ylabel() == "makespan (mean)"
    x, y, low, high = errorbars(ax)
    assert x.tolist() == [8.0, 72.0]
    values = {n: 100 + 10 * np.arange(4) + float(n) for n in (8, 72)}
    assert y.tolist() == pytest.approx([values[8].mean(), values[72].mean()])
    np.testing.assert_allclose(
        np.column_stack([low, high]), [by_hand_t(values[8]), by_hand_t(values[72])]
    )
    assert ticks(ax) == ["8\nn=4", "72\nn=4"]
    assert ax.get_ylim()[0] > 50  # a mean's axis, not the rate's [-0.03, 1.03]


def test_sweep_figure_of_a_config_group_places_its_names_side_by_side() -> None:
    rows = pd.DataFrame(
        {
            "planner": ["passino", "paper", "paper", "passino", "paper"],
            "success": [1.0, 1.0, 0.0, 1.0, 1.0],
        }
    )
    fig = sweep_figure(rows, "success", "planner", True, "5 runs")
    (ax,) = fig.axes
    x, y, _, _ = errorbars(ax)
    assert x.tolist() == [0.0, 1.0]  # sorted names at 0, 1, ...
    assert y.tolist() == pytest.approx([2 / 3, 1.0])
    assert ticks(ax) == ["paper\nn=3", "passino\nn=2"]


def test_sweep_figure_of_many_values_keeps_the_default_ticks() -> None:
    values = np.arange(1, 21, dtype=float)
    rows = pd.DataFrame({"planner.contour_radius": values, "makespan": 10 * values})
    fig = sweep_figure(rows, "makespan", "planner.contour_radius", False, "20 runs")
    (ax,) = fig.axes
    x, y, low, high = errorbars(ax)
    assert x.tolist() == values.tolist() and y.tolist() == (10 * values).tolist()
    np.testing.assert_array_equal(low, y)  # one run per value: no interval, a zero-length bar
    np.testing.assert_array_equal(high, y)
    assert not any("n=" in tick for tick in ticks(ax))  # 20 values: no per-value counts


def test_sweep_figure_counts_a_null_value_as_a_value_of_its_own() -> None:
    """A sensing sweep against full knowledge (`sensing.range=null,2,4`): the null runs are a
    point of their own, drawn last, the numbers side by side before it."""
    by = "sensing.range"
    table = pd.DataFrame(
        {
            "status": ["complete"] * 7 + ["failed"],
            by: [None, None, 2.0, 2.0, 4.0, 4.0, 4.0, None],
            "success": [True, True, False, True, True, True, True, None],
        }
    )
    rows, boolean = complete_rows(table, "success", by, Path("t"))
    assert len(rows) == 7  # the complete null runs stay
    fig = sweep_figure(rows, "success", by, boolean, "7 complete runs")
    (ax,) = fig.axes
    x, y, low, high = errorbars(ax)
    assert x.tolist() == [0.0, 1.0, 2.0]
    assert y.tolist() == [0.5, 1.0, 1.0]
    expected = [by_hand_wilson(0.5, 2), by_hand_wilson(1.0, 3), by_hand_wilson(1.0, 2)]
    np.testing.assert_allclose(np.column_stack([low, high]), expected)
    assert ticks(ax) == ["2\nn=2", "4\nn=3", "null\nn=2"]
    assert ax.get_xlabel() == "sensing.range (n = runs per value)"
