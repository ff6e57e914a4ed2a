"""A comparison table as markdown, readable as a paper's table: rates as `97% [92, 99]`.

One column per key (the planner and the other swept choices), then the run counts, then the
compared metrics, each defined in the legend below the table (`DEFINITIONS`). A value that no run
gives (no complete run, no run in which all arrived, a key a planner lacks) is written `—`.
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

NONE = "—"
COUNTS = ("runs", "complete", "incomplete", "failed")
DEFINITIONS = {  # header: its definition; every rate and mean is over a row's complete runs
    "runs": "every run folder of the row; `complete` ran to its end, `incomplete` was interrupted "
    "or cut short, `failed` is a job that failed or a log that is missing, corrupt or changed "
    "(their reasons: `python -m pipelines.aggregate`); the rates and means are over the "
    "complete runs only",
    "success": "the share of complete runs in which every vehicle arrived with no contact and no "
    "core entry, with its 95% Wilson interval, in percent",
    "all arrived": "the share of complete runs in which every vehicle arrived (within its goal "
    "tolerance), with its 95% Wilson interval, in percent",
    "path ratio": "the mean over the complete runs with an arrived vehicle of the run's mean path "
    "ratio (path length over the straight line to the edge of the goal's tolerance disc, arrived "
    "vehicles only)",
    "makespan": "the mean over the complete runs in which every vehicle arrived of the step of "
    "the last arrival",
    "min separation": "the mean over the complete runs of the run's smallest distance between two "
    "vehicles; in brackets, the smallest over those runs",
    "contacts": "the mean over the complete runs of the vehicle-poses closer than two vehicle "
    "radii to another vehicle (a pair counts for both); in brackets, the complete runs with any",
    "core entries": "the mean over the complete runs of the vehicle-poses inside an obstacle's "
    "core (closer than core_radius v_i to its centre); in brackets, the complete runs with any",
    "stuck": "the mean over the complete runs of the vehicles stuck at the end (away from the "
    "goal and less than `stuck_progress` closer to it over the last `stuck_window` steps: 1.0 "
    "and 100 unless the metrics were computed otherwise); in brackets, the complete runs with any",
    "planner ms/step": "the mean over the complete runs of the run's mean wall-clock planner time "
    "per step, all vehicles together, in milliseconds (timing.json; depends on the machine)",
}


Row = dict[Any, Any]  # a comparison table's row (its columns: str)


def rate(row: Row, name: str) -> str:
    """`97% [92, 99]`: the rate and its Wilson interval in whole percent."""
    if row["complete"] == 0:
        return NONE
    low, high = (100 * row[f"{name}_ci_{s}"] for s in ("low", "high"))
    return f"{100 * row[f'{name}_rate']:.0f}% [{low:.0f}, {high:.0f}]"


def number(value: Any, digits: int) -> str:
    return NONE if value is None or pd.isna(value) else f"{value:.{digits}f}"


def mean(row: Row, name: str, digits: int, extra: str | None = None) -> str:
    """The metric's mean, then `extra` (a column of the row) in brackets."""
    text = number(row[f"{name}_mean"], digits)
    if extra is None or text == NONE:
        return text
    aside = row[extra]
    return f"{text} ({number(aside, digits) if isinstance(aside, float) else aside})"


def key_value(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return NONE
    return f"{value:g}" if isinstance(value, float) else str(value).replace("|", r"\|")


def cells(row: Row, keys: list[str]) -> list[str]:
    """The row's cells, in the order of `header`."""
    return [
        *(key_value(row[k]) for k in keys),
        *(str(row[c]) for c in COUNTS),
        rate(row, "success"),
        rate(row, "all_arrived"),
        mean(row, "mean_path_ratio", 2),
        mean(row, "makespan", 0),
        mean(row, "min_separation", 2, "min_separation_min"),
        mean(row, "contacts", 2, "contacts_runs"),
        mean(row, "steps_in_core", 2, "steps_in_core_runs"),
        mean(row, "stuck", 2, "stuck_runs"),
        mean(row, "planner_ms_per_step", 2),
    ]


def header(keys: list[str]) -> list[str]:
    return [*keys, *COUNTS, *list(DEFINITIONS)[1:]]


def markdown(table: pd.DataFrame, keys: list[str], scenario: str, sources: str) -> str:
    """The comparison of one scenario: a title, the table and its legend."""
    columns = header(keys)
    lines = [
        f"## {scenario}",
        "",
        f"{int(table['runs'].sum())} runs ({int(table['complete'].sum())} complete, "
        f"{int(table['incomplete'].sum())} incomplete, {int(table['failed'].sum())} failed) "
        f"from {sources}.",
        "",
        "| " + " | ".join(columns) + " |",
        "|" + "|".join("---" if c in keys else "---:" for c in columns) + "|",
        *("| " + " | ".join(cells(row, keys)) + " |" for row in table.to_dict("records")),
        "",
        *(f"- **{name}**: {text}." for name, text in DEFINITIONS.items()),
        "",
    ]
    return "\n".join(lines)
