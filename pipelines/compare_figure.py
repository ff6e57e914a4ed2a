"""The comparison figure of one scenario: one tick per row of its comparison table.

Above, the success and all-arrived rates with their 95% Wilson intervals; below, the mean path
ratio with its 95% t interval; both over the row's complete runs, their count under each tick.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from pipelines.compare_report import key_value
from pipelines.drawing import new_figure

RATES = (("success", "success", "o"), ("all_arrived", "all arrived", "s"))
OFFSET = 0.12  # the two rates of a row, side by side


def tick_labels(table: pd.DataFrame, keys: list[str]) -> list[str]:
    """Per row: the first key's value, the others as key=value, one per line, then n."""
    return [
        "\n".join(
            [
                key_value(row[keys[0]]),
                *(f"{k}={key_value(row[k])}" for k in keys[1:]),
                f"n={row['complete']}",
            ]
        )
        for row in table.to_dict("records")
    ]


def interval_bars(ax: Axes, x: np.ndarray, table: pd.DataFrame, name: str, **style: object) -> None:
    """`name`'s value (`_rate` or `_mean`) at x with its interval (`_ci_low`, `_ci_high`)."""
    value = table[f"{name}_rate" if f"{name}_rate" in table else f"{name}_mean"].to_numpy(float)
    low, high = table[f"{name}_ci_low"].to_numpy(float), table[f"{name}_ci_high"].to_numpy(float)
    error = np.nan_to_num(np.stack([value - low, high - value]))
    ax.errorbar(x, value, yerr=error, capsize=4, linestyle="none", **style)  # type: ignore[arg-type]


def comparison_figure(table: pd.DataFrame, keys: list[str], scenario: str) -> Figure:
    """The rates and the path ratio of each row of `table`, grouped by `keys`."""
    x = np.arange(len(table), dtype=float)
    labels = tick_labels(table, keys)
    fig = new_figure((max(7.0, 2.5 + 1.4 * len(table)), 6.0))
    rates, ratio = fig.subplots(2, 1, sharex=True)
    for i, (name, label, marker) in enumerate(RATES):
        interval_bars(rates, x + (i - 0.5) * 2 * OFFSET, table, name, marker=marker, label=label)
    rates.set(ylim=(-0.03, 1.03), ylabel="rate (95% Wilson interval)")
    rates.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    interval_bars(ratio, x, table, "mean_path_ratio", marker="o", color="tab:green")
    ratio.set(ylabel="mean path ratio (95% t interval)")
    if table["mean_path_ratio_n"].sum() == 0:
        ratio.text(0.5, 0.5, "no arrived vehicle", transform=ratio.transAxes, ha="center")
    ratio.set_xticks(x, labels)
    ratio.set_xlim(-0.5, len(table) - 0.5)
    for ax in (rates, ratio):
        ax.grid(alpha=0.3)
    total, complete = int(table["runs"].sum()), int(table["complete"].sum())
    by = " / ".join(keys)
    fig.suptitle(f"{scenario}: by {by}, over complete runs ({complete} of {total} runs)")
    return fig
