"""The sweep figure: a metric of an aggregate table against a swept parameter.

Only rows with status `complete` count: a boolean metric is drawn as a rate with its 95% Wilson
interval, a numeric one as a mean with its 95% t interval (`pipelines.stats`). Runs whose swept
value is null (`sensing.range=null`: full knowledge) are a value of their own, drawn last.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from pipelines import stats
from pipelines.drawing import TRACE_SIZE, new_figure, save
from troop.log_contract import COMPLETE

NULL = "null"  # Hydra's spelling of a swept None, the tick of the runs that have it


class TableError(Exception):
    """An aggregate table that cannot be plotted: missing, unreadable or lacking a column."""


def read_table(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise TableError(f"{path}: no such file")
    try:
        return pd.read_csv(path) if path.suffix == ".csv" else pd.read_parquet(path)
    except (OSError, ValueError) as error:
        raise TableError(f"{path}: not a readable table (parquet or CSV) ({error})") from error


def complete_rows(
    table: pd.DataFrame, metric: str, by: str, source: Path
) -> tuple[pd.DataFrame, bool]:
    """The complete runs' (by, metric) with a value of the metric (`by` may be null), metric as
    float, and whether the metric is boolean. TableError if the table cannot give them."""
    for column in ("status", by, metric):
        if column not in table.columns:
            known = ", ".join(map(str, table.columns))
            raise TableError(f"{source}: no column {column!r} (columns: {known})")
    rows = table.loc[table["status"] == COMPLETE, [by, metric]].dropna(subset=[metric])
    if rows.empty:
        raise TableError(f"{source}: no complete run with a value of {metric!r}")
    kind = pd.api.types.infer_dtype(rows[metric], skipna=True)
    if kind not in ("boolean", "integer", "floating", "mixed-integer-float"):
        raise TableError(f"{source}: column {metric!r} is {kind}, not boolean or numeric")
    return rows.assign(**{metric: rows[metric].astype(float)}), kind == "boolean"


def summarise(rows: pd.DataFrame, metric: str, by: str, boolean: bool) -> pd.DataFrame:
    """One row per value of `by`: n, mean (the rate for a boolean metric), low, high (95%)."""
    grouped = rows.groupby(by, sort=True, dropna=False)[metric]  # null last
    summary = grouped.agg(n="count", mean="mean", std="std")
    n, mean = summary["n"].to_numpy(float), summary["mean"].to_numpy()
    if boolean:
        low, high = stats.wilson(mean * n, n)
    else:
        half = stats.t_half_width(summary["std"].to_numpy(), n)
        low, high = mean - half, mean + half
    return summary.assign(low=low, high=high)


def sweep_figure(rows: pd.DataFrame, metric: str, by: str, boolean: bool, note: str) -> Figure:
    """The metric's mean (a rate if boolean) per value of `by`, with 95% intervals; the count of
    runs under each tick. Numeric values are placed at their values, others (and numbers beside a
    null) side by side. `note` says which runs are counted."""
    summary = summarise(rows, metric, by, boolean)
    index = summary.index
    numbers = pd.api.types.is_numeric_dtype(index) and not pd.api.types.is_bool_dtype(index)
    numeric = numbers and not index.hasnans
    x = index.to_numpy(float) if numeric else np.arange(len(summary))
    mean = summary["mean"].to_numpy()
    error = np.nan_to_num(np.stack([mean - summary["low"], summary["high"] - mean]))
    fig = new_figure(TRACE_SIZE)
    ax = fig.add_subplot()
    ax.errorbar(x, mean, yerr=error, fmt="o-", capsize=4)
    statistic = "rate with 95% Wilson interval" if boolean else "mean with 95% t interval"
    ax.set(
        xlabel=f"{by} (n = runs per value)",
        ylabel=f"{metric} ({'rate' if boolean else 'mean'})",
        title=f"{metric} by {by}: {statistic}\n{note}",
    )
    if not numeric or len(x) <= 12:
        ticks = [NULL if pd.isna(v) else f"{v:g}" if numbers else str(v) for v in index]
        ax.set_xticks(x, [f"{t}\nn={n}" for t, n in zip(ticks, summary["n"], strict=True)])
    if boolean:
        ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    return fig


def table_figure(table: Path, metric: str, by: str, out: Path | None = None) -> Path:
    """Write the sweep figure of `metric` against `by` from the aggregate table at `table`."""
    frame = read_table(table)
    rows, boolean = complete_rows(frame, metric, by, table)
    complete = int((frame["status"] == COMPLETE).sum())
    note = f"{len(rows)} complete runs with a value ({complete} complete of {len(frame)} runs)"
    out = out or table.parent / "figures" / f"{metric}_by_{by}.png"
    save(sweep_figure(rows, metric, by, boolean, note), out)
    return out
