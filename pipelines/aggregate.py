"""Aggregate runs into tables: one row per run, and a summary per setting of the swept parameters.

    python -m pipelines.aggregate SWEEP_FOLDER          # or several run folders, with --out DIR

A run is a folder that holds `run.mcap` or Hydra's `.hydra/`; a sweep job that failed holds
`failed.json` with the error. A log that differs from the digest its run recorded in `run.json`
(changed, truncated) is a failed run; `verified` says whether the log matched that digest (False
for a run without one). Its metrics come from its `metrics.json` when that may be reused
(pipelines.metrics.cached: computed from these very files), else from the log (and are written
beside it). The swept parameters are the overrides in `.hydra/overrides.yaml`, their values
taken from the run's own logged config (for a run without metrics, from the config Hydra
composed for it, `.hydra/config.yaml`, which also gives its `scenario` name). Each run's
config-group choices (the planner, scenario, sensing... it composed, overridden or not) are its
`choices.<group>` columns, from `.hydra/hydra.yaml` (`hydra.runtime.choices`). Failed,
incomplete or corrupt runs stay in `runs.*` with their reason; a bad sidecar file (metrics.json,
run.json, failed.json, timing.json, overrides.yaml, hydra.yaml, config.yaml) never stops the
others' rows; `summary.*` is computed over complete runs, grouped by the swept parameters other
than `seed`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, NamedTuple

import pandas as pd
import yaml

from pipelines import stats, yaml_blocks
from pipelines.integrity import mismatch, read_recorded
from pipelines.metrics import cached_metrics
from pipelines.read import LogError
from troop.atomic import file_digest, write_atomically
from troop.log_contract import (
    COMPLETE,
    DONE_FILE,
    FAILED_FILE,
    INCOMPLETE,
    LOG_FILE,
    UNLOGGED,
)

NUMERIC = (
    "steps",
    "arrived",
    "makespan",
    "mean_steps_to_arrive",
    "mean_path_ratio",
    "min_separation",
    "steps_below_safe",
    "contacts",
    "min_clearance",
    "steps_in_core",
    "mean_heading_change",
    "stuck",
    "obstacles_discovered",
    "steps_incomplete_map",
    "planner_ms_per_step",
)
RATES = ("success", "all_arrived")
CHOICE = "choices."  # the prefix of the config-group choice columns: choices.planner


def find_runs(paths: list[Path]) -> list[Path]:
    """Run folders at or below `paths`, sorted: folders holding run.mcap or .hydra/."""
    found: set[Path] = set()
    for path in paths:
        if not path.exists():
            raise LogError(f"{path}: no such file or folder")
        if path.is_file():
            found.add(path.parent)
            continue
        marks = [*path.rglob(LOG_FILE), *(p.parent for p in path.rglob(".hydra"))]
        found.update(m.parent if m.name == LOG_FILE else m for m in marks)
        if (path / LOG_FILE).exists() or (path / ".hydra").is_dir():
            found.add(path)
    return sorted(found)


def read_yaml(path: Path) -> Any:
    """The YAML document at `path`, its values shared with other jobs' (read, never changed:
    `yaml_blocks`); None if it cannot be read."""
    try:
        return yaml_blocks.load(path.read_bytes())
    except Exception:  # unreadable, not YAML, or YAML the safe loader cannot construct
        return None


def overrides(folder: Path) -> dict[str, Any]:
    """The job's own overrides (`key=value`), without Hydra's; none from a bad file."""
    lines = read_yaml(folder / ".hydra" / "overrides.yaml") or []
    if not isinstance(lines, list):
        return {}
    found = {}
    for line in lines:
        key, _, value = str(line).lstrip("+~").partition("=")
        if not key.startswith("hydra"):
            found[key] = override_value(value)
    return found


def choices(folder: Path) -> dict[str, str]:
    """The config-group choices the job composed (Hydra's own groups aside), as columns
    `choices.<group>`: {"choices.planner": "paper", ...}; none from a bad hydra.yaml."""
    data = read_yaml(folder / ".hydra" / "hydra.yaml")
    found = lookup(data, "hydra.runtime.choices") if isinstance(data, dict) else None
    if not isinstance(found, dict):
        return {}
    return {
        f"{CHOICE}{group}": str(choice)
        for group, choice in found.items()
        if str(group).partition("/")[0] != "hydra" and choice is not None
    }


def override_value(text: str) -> Any:
    """An override's value as YAML reads it (its text when YAML cannot)."""
    try:
        return yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        return text


def lookup(config: dict[str, Any], key: str) -> Any:
    node: Any = config
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def run_row(folder: Path, swept: dict[str, Any]) -> dict[str, Any]:
    """One run's metrics (fresh or recomputed), or its failure; swept values from its config,
    lists (the discovery steps) as JSON text."""
    row: dict[str, Any] = {"run": str(folder)}
    hydra_config = read_yaml(folder / ".hydra" / "config.yaml")
    hydra_config = hydra_config if isinstance(hydra_config, dict) else {}
    failure = read_failure(folder)
    if failure is not None:
        return {**row, **composed(hydra_config, swept), "status": "failed", "reason": failure}
    if unlogged(folder, hydra_config):
        reason = "record.mcap=false: the run wrote no log to summarise"
        return {**row, **composed(hydra_config, swept), "status": UNLOGGED, "reason": reason}
    try:
        verified, summary = verified_metrics(folder)
    except LogError as error:  # failed; incomplete if it stopped before its first step
        return {
            **row,
            **composed(hydra_config, swept),
            "status": error.status,
            "reason": str(error),
        }
    except Exception as error:  # a log this version cannot summarise: its row, not a crash
        reason = f"{folder}: cannot be summarised ({type(error).__name__}: {error})"
        return {**row, **composed(hydra_config, swept), "status": "failed", "reason": reason}
    config = summary.pop("config")
    summary.pop("inputs", None)
    summary = {k: json.dumps(v) if isinstance(v, list) else v for k, v in summary.items()}
    values = {key: swept_value(lookup(config, key), swept[key]) for key in swept}
    return {**row, **values, **summary, **row, "verified": verified}  # its folder now, if moved


def composed(config: dict[str, Any], swept: dict[str, Any]) -> dict[str, Any]:
    """A run without metrics: its swept values and scenario name from the config Hydra composed
    for it (`config`, its `.hydra/config.yaml`; the overrides' own values where that does not
    say), and `verified` False."""
    values = {key: swept_value(lookup(config, key), swept[key]) for key in swept}
    name = lookup(config, "scenario.name")
    return {**values, **({} if name is None else {"scenario": name}), "verified": False}


def unlogged(folder: Path, config: dict[str, Any]) -> bool:
    """A finished run (its run.json is there) whose config (`config`, as composed) told it to
    write no run.mcap."""
    wanted = lookup(config, "record.mcap")
    recorded = read_recorded(folder)
    return wanted is False and recorded.outputs is not None and LOG_FILE not in recorded.outputs


def swept_value(logged: Any, override: Any) -> Any:
    """The logged value of a swept key; the override's own text where that is not a scalar
    (a config group such as `planner=passino`, or a list)."""
    if logged is None or isinstance(logged, dict | list):
        return override if not isinstance(override, dict | list) else json.dumps(override)
    return logged


def read_failure(folder: Path) -> str | None:
    """The error troop wrote to failed.json for a sweep job that failed, if any (a failed.json
    that cannot be read still says the job failed)."""
    path = folder / FAILED_FILE
    try:
        data = json.loads(path.read_bytes())
    except FileNotFoundError:
        return None
    except (OSError, ValueError, RecursionError) as error:
        return f"the job failed; {path} is unreadable ({error})"
    if isinstance(data, dict) and "error" in data:
        return str(data["error"])
    return f"the job failed; {path} holds no error"


def verified_metrics(folder: Path) -> tuple[bool, dict[str, Any]]:
    """Whether the log is the one its run.json recorded, and its metrics (`cached_metrics`).
    Raises LogError for a log that is missing, differs from run.json's digest, or is bad."""
    log = folder / LOG_FILE
    recorded = read_recorded(folder)
    entry = (recorded.outputs or {}).get(LOG_FILE)
    if not log.is_file():
        listed = f", though {DONE_FILE} lists it" if entry is not None else ""
        raise LogError(f"{log}: no such file (the job did not write its log{listed})")
    try:
        digest = file_digest(log)
    except OSError as error:
        raise LogError(f"{log}: unreadable ({error.strerror})") from error
    if entry is not None:
        reason = mismatch(log, entry, digest)
        if reason is not None:
            raise LogError(f"{log}: {reason}")
    return entry is not None, cached_metrics(folder, log=digest)


def mean_interval(values: pd.Series) -> tuple[float, float, float, float]:
    """Mean, standard deviation and the 95% t interval of the numeric values."""
    return stats.mean_interval(pd.to_numeric(values, errors="coerce").dropna().to_numpy(float))


def summarise(group: pd.DataFrame) -> dict[str, Any]:
    complete = group[group["status"] == COMPLETE]
    row: dict[str, Any] = {
        "runs": len(group),
        "complete": len(complete),
        "incomplete": int((group["status"] == INCOMPLETE).sum()),
        "failed": int((group["status"] == "failed").sum()),
        "unlogged": int((group["status"] == UNLOGGED).sum()),
    }
    for name in RATES:
        hits = int(complete[name].astype(bool).sum()) if name in complete else 0
        low, high = (float(v) for v in stats.wilson(hits, len(complete)))
        rate = hits / len(complete) if len(complete) else math.nan
        row.update({f"{name}_rate": rate, f"{name}_ci_low": low, f"{name}_ci_high": high})
    for name in NUMERIC:
        if name in complete:
            mean, std, low, high = mean_interval(complete[name])
            row.update(
                {
                    f"{name}_mean": mean,
                    f"{name}_std": std,
                    f"{name}_ci_low": low,
                    f"{name}_ci_high": high,
                }
            )
    return row


def table_of(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """The rows as a table; columns of whole numbers stay integers (nullable) despite the gaps
    that failed runs leave. A column of mixed kinds (an override's value read from a bad
    overrides.yaml beside numbers, a number beyond 64 bits) holds the values' text."""
    runs = pd.DataFrame(rows)
    for column in runs.columns:
        values = [row[column] for row in rows if row.get(column) is not None]
        kinds = {kind_of(v) for v in values}
        if kinds == {"integer"}:
            runs[column] = runs[column].astype("Int64")
        elif (len(kinds) > 1 and kinds != {"integer", "number"}) or kinds == {"other"}:
            text = [None if row.get(column) is None else str(row[column]) for row in rows]
            runs[column] = pd.Series(text, index=runs.index, dtype=object)
    return runs


def kind_of(value: Any) -> str:
    """How a table column can hold `value`: flag, integer (64-bit), number, text or other."""
    if isinstance(value, bool):
        return "flag"
    if isinstance(value, int):
        return "integer" if -(2**63) <= value < 2**63 else "other"
    return {float: "number", str: "text"}.get(type(value), "other")


def summary_table(runs: pd.DataFrame, overridden: list[str]) -> pd.DataFrame:
    """Summaries grouped by the overrides that take more than one value, `seed` aside."""
    by = [k for k in overridden if k != "seed" and runs[k].astype(str).nunique(dropna=False) > 1]
    if not by:
        return pd.DataFrame([summarise(runs)])
    rows = [
        {**dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True)), **summarise(g)}
        for key, g in runs.groupby(by, dropna=False, sort=True)
    ]
    return pd.DataFrame(rows)


class Runs(NamedTuple):
    folders: list[Path]  # the run folders, sorted
    table: pd.DataFrame  # one row per folder (run_row), with its choices.<group> columns
    swept: list[str]  # the overridden keys, sorted


def runs_table(paths: list[Path]) -> Runs:
    """The runs at or below `paths` (LogError if there are none) and their table."""
    folders = find_runs(paths)
    if not folders:
        raise LogError(f"{', '.join(map(str, paths))}: no run folders (run.mcap or .hydra/)")
    swept_by_run = {folder: overrides(folder) for folder in folders}
    keys = sorted({key for values in swept_by_run.values() for key in values})
    rows = [
        {**run_row(f, {k: swept_by_run[f].get(k) for k in keys}), **choices(f)} for f in folders
    ]
    return Runs(folders, table_of(rows), keys)


def aggregate(paths: list[Path], out: Path | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Write runs.* and summary.* (parquet and CSV) into `out` (default: the one folder given)."""
    folders, runs, keys = runs_table(paths)
    summary = summary_table(runs, keys)
    out = out or (paths[0] if len(paths) == 1 and paths[0].is_dir() else common_parent(folders))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise LogError(f"{out}: cannot write the tables there ({error})") from error
    for name, table in (("runs", runs), ("summary", summary)):
        write_table(out, name, table)
    return runs, summary


def write_table(out: Path, name: str, table: pd.DataFrame) -> None:
    """`table` as out/`name`.parquet and out/`name`.csv."""
    write_atomically(out / f"{name}.parquet", lambda p: table.to_parquet(p, index=False))
    write_atomically(out / f"{name}.csv", lambda p: table.to_csv(p, index=False))


def common_parent(folders: list[Path]) -> Path:
    return Path(os.path.commonpath([str(f.resolve()) for f in folders]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.aggregate",
        description="One table of runs and a summary by swept parameter (parquet and CSV).",
    )
    parser.add_argument("paths", nargs="+", type=Path, help="a sweep folder, or run folders")
    parser.add_argument("--out", type=Path, default=None, help="where to write the tables")
    args = parser.parse_args(argv)
    try:
        runs, summary = aggregate(args.paths, args.out)
    except LogError as error:
        print(f"pipelines.aggregate: error: {error}", file=sys.stderr)
        return 1
    bad = runs[~runs["status"].isin([COMPLETE, UNLOGGED])]
    print(f"{len(runs)} runs: {len(runs) - len(bad)} complete, {len(summary)} settings")
    for _, row in bad.iterrows():
        print(f"  {row['status']}: {row['run']}: {row['reason']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
