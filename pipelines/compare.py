"""Compare planners (and any other swept choice) per scenario: a paper's table and a figure.

    python -m pipelines.compare SWEEP [SWEEP ...] [--out DIR]   # default DIR: SWEEP/compare

The runs are the aggregate's (`pipelines.aggregate.runs_table`: every run folder below the paths,
its metrics reused or computed, failed and incomplete runs kept with their reason). They are split
by scenario (`scenario.name`; for a run without metrics, the name in its `.hydra/config.yaml`)
and grouped, within each, by the planner and every other swept choice that takes more
than one value over all the runs given (`seed` aside): a config group by the name of its choice
(the run's `choices.<group>`), any other override by its logged value. One row per combination;
its rates and means are over its complete runs (defined in `pipelines.compare_report`), and every
run is counted in `runs` with `complete`, `incomplete` and `failed`. Per scenario, into DIR:
`<scenario>.md`, `.csv`, `.parquet` and `.png` (success and all-arrived rates with their 95%
Wilson intervals, and the mean path ratio with its 95% t interval), each written whole or not at
all. A scenario's name other than letters, digits, `.`, `_` and `-` is written with `_` in the
file names (`no_scenario_name` for runs whose scenario nothing records).
"""

from __future__ import annotations

import argparse
import re
import sys
from functools import partial
from pathlib import Path
from typing import Any

import pandas as pd

from pipelines import aggregate
from pipelines.aggregate import CHOICE, RATES, runs_table, write_table
from pipelines.compare_figure import comparison_figure
from pipelines.compare_report import markdown
from pipelines.drawing import save
from pipelines.read import LogError
from troop.atomic import write_atomically
from troop.log_contract import COMPLETE

MEANS = (  # metrics averaged over complete runs, in the table's order
    "mean_path_ratio",
    "makespan",
    "min_separation",
    "contacts",
    "steps_in_core",
    "stuck",
    "planner_ms_per_step",
)
ANY = ("contacts", "steps_in_core", "stuck")  # also counted: the complete runs with any
NOT_KNOWN = "(not known)"  # the scenario of a run whose name nothing records


def scenario_names(runs: pd.DataFrame) -> pd.Series:
    """Each run's scenario.name (the aggregate's `scenario`: from its metrics, or for a run
    without them from the config Hydra composed), else the name of its scenario choice;
    NOT_KNOWN when neither says."""
    none = pd.Series(None, index=runs.index, dtype=object)
    names = runs.get("scenario", none).astype(object)
    names = names.where(names.notna(), runs.get(f"{CHOICE}scenario", none))
    return names.where(names.notna(), NOT_KNOWN).astype(str)


def comparison_keys(runs: pd.DataFrame, swept: list[str]) -> list[str]:
    """The columns a comparison groups by: the planner's choice, then every other choice column
    and non-group override (seed and the scenario aside) that takes more than one value."""
    groups = {c.removeprefix(CHOICE) for c in runs.columns if c.startswith(CHOICE)}
    candidates = [f"{CHOICE}{g}" for g in sorted(groups - {"planner", "scenario"})]
    candidates += [k for k in swept if k not in groups and k != "seed"]
    varying = [k for k in candidates if runs[k].astype(str).nunique(dropna=False) > 1]
    return [f"{CHOICE}planner", *varying]


def summarise(group: pd.DataFrame) -> dict[str, Any]:
    """The aggregate's summary of one combination's runs (counts, rates with Wilson intervals,
    means with t intervals over its complete runs) for the compared metrics, with each rate's
    count of runs, each mean's count of values, the runs with any contact, core entry or stuck
    vehicle, and the smallest min separation."""
    summary = aggregate.summarise(group)
    row = {k: summary[k] for k in ("runs", "complete", "incomplete", "failed")}
    complete = group[group["status"] == COMPLETE]
    for name in RATES:
        hits = int(complete[name].astype(bool).sum()) if name in complete else 0
        row[f"{name}_count"] = hits
        row.update({f"{name}_{s}": summary[f"{name}_{s}"] for s in ("rate", "ci_low", "ci_high")})
    for name in MEANS:
        values = pd.to_numeric(complete.get(name, pd.Series()), errors="coerce").dropna()
        row[f"{name}_n"] = len(values)
        for s in ("mean", "std", "ci_low", "ci_high"):
            row[f"{name}_{s}"] = summary.get(f"{name}_{s}", float("nan"))
        if name in ANY:
            row[f"{name}_runs"] = int((values > 0).sum())
        if name == "min_separation":
            row["min_separation_min"] = values.min()
    return row


def comparison_table(runs: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """One row per combination of the `keys` (sorted; a missing value is one of its own), the
    keys named without their `choices.` prefix."""
    frame = runs.assign(**{k: runs.get(k) for k in keys})
    rows = [
        {**dict(zip(keys, key, strict=True)), **summarise(group)}
        for key, group in frame.groupby(keys, dropna=False, sort=True)
    ]
    table = pd.DataFrame(rows)
    return table.rename(columns={k: k.removeprefix(CHOICE) for k in keys})


def comparisons(runs: pd.DataFrame, swept: list[str]) -> tuple[list[str], dict[str, pd.DataFrame]]:
    """The tables' key columns and {scenario name: its comparison table}, scenarios sorted."""
    keys = comparison_keys(runs, swept)
    names = scenario_names(runs)
    tables = {name: comparison_table(runs[names == name], keys) for name in sorted(names.unique())}
    return [k.removeprefix(CHOICE) for k in keys], tables


def file_stem(scenario: str) -> str:
    """The scenario's name as a file name: other than letters, digits, `.`, `_`, `-` as `_`."""
    return "no_scenario_name" if scenario == NOT_KNOWN else re.sub(r"[^\w.-]", "_", scenario)


def compare(paths: list[Path], out: Path | None = None) -> tuple[pd.DataFrame, dict[str, Path]]:
    """Write each scenario's comparison into `out` (default: the first path's `compare/`):
    -> (the runs table, {scenario: its markdown file})."""
    _, runs, swept = runs_table(paths)
    out = out or (paths[0] if paths[0].is_dir() else paths[0].parent) / "compare"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise LogError(f"{out}: cannot write the comparison there ({error})") from error
    written = {}
    sources = ", ".join(map(str, paths))
    keys, tables = comparisons(runs, swept)
    for scenario, table in tables.items():
        stem = file_stem(scenario)  # may hold dots: never Path.with_suffix
        text = markdown(table, keys, scenario, sources)
        write_atomically(out / f"{stem}.md", partial(Path.write_text, data=text))
        write_table(out, stem, table)
        save(comparison_figure(table, keys, scenario), out / f"{stem}.png")
        written[scenario] = out / f"{stem}.md"
    return runs, written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.compare",
        description="Compare planners and any other swept choice, one table (markdown, CSV, "
        "parquet) and one figure (PNG) per scenario, from sweep folders or run folders.",
    )
    parser.add_argument("paths", nargs="+", type=Path, help="sweep folders, or run folders")
    parser.add_argument(
        "--out", type=Path, default=None, help="where to write (default: FIRST_PATH/compare)"
    )
    args = parser.parse_args(argv)
    try:
        runs, written = compare(args.paths, args.out)
    except LogError as error:
        print(f"pipelines.compare: error: {error}", file=sys.stderr)
        return 1
    bad = runs[runs["status"] != COMPLETE]
    scenarios = f"{len(written)} scenario{'' if len(written) == 1 else 's'}"
    print(f"{len(runs)} runs: {len(runs) - len(bad)} complete, {scenarios}")
    for scenario, path in written.items():
        print(f"  {scenario}: {path}")
    for _, row in bad.iterrows():
        print(f"  {row['status']}: {row['run']}: {row['reason']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
