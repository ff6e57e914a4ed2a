"""`python -m troop.tuned TUNING_DIR [--out FILE]`: a tuning's best trial as a planner config.

Writes the shipped conf/planner/<planner>_tuned.yaml (or FILE): `defaults: [<planner>, _self_]`
and the best parameters that optimization_results.yaml (Hydra's Optuna sweeper) lists, under a
header naming the tuning's command, its trials and the best objective. `python -m troop.run
planner=<planner>_tuned` then runs the tuned planner (with --config-dir for a FILE elsewhere).
"""

from __future__ import annotations

import argparse
import importlib.resources
import json
import shlex
import sys
from pathlib import Path
from typing import Any, NoReturn

import yaml

from troop.app.configs import config_path
from troop.app.trials import RESULTS_FILE, TUNING_FILE, trial_records, values_text
from troop.atomic import write_atomically
from troop.config.rules import safe_name
from troop.errors import UserError

PREFIX = "planner."  # a planner config holds the planner's keys only


def nested(params: dict[str, Any]) -> dict[str, Any]:
    """`{"planner.perturbation.fraction": 0.1}` -> `{"perturbation": {"fraction": 0.1}}`."""
    tree: dict[str, Any] = {}
    for key, value in params.items():
        if not key.startswith(PREFIX):
            raise UserError(f"{key}: a tuned planner config holds planner keys only")
        *path, last = key.removeprefix(PREFIX).split(".")
        node = tree
        for part in path:
            node = node.setdefault(part, {})
        node[last] = value
    return tree


def read_tuning(folder: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The tuning's description (tuning.json) and Optuna's results. Raises UserError."""
    try:
        about = json.loads((folder / TUNING_FILE).read_text())
        results = yaml.safe_load((folder / RESULTS_FILE).read_text())
    except FileNotFoundError as error:
        raise UserError(
            f"{folder}: no {Path(str(error.filename)).name}; is it a finished "
            "tuning's folder (python -m troop.tune)?"
        ) from None
    except (OSError, ValueError, yaml.YAMLError) as error:
        raise UserError(f"{folder}: cannot read the tuning ({error})") from None
    return about, results


def tuned_text(folder: Path) -> tuple[str, str]:
    """The planner's name and the text of its tuned config."""
    about, results = read_tuning(folder)
    records = trial_records(folder)
    best = next((r for r in records if r.get("objective") == results["best_value"]), None)
    if best is None:
        raise UserError(f"{folder}: no trial record of the best value {results['best_value']}")
    planner = str(about["planner"])
    failed = sum(r["state"] == "failed" for r in records)
    first, last = about["seeds"]
    header = [
        f"planner={planner} tuned by `python -m troop.tune {shlex.join(about['argv'])}`:",
        f"{len(records)} trials ({failed} failed), {about['sampler']}, seeds {first}..{last} on "
        f"{', '.join(about['scenarios'])};",
        f"best trial {best['trial']}: {values_text(best)}.",
        f"Written by `python -m troop.tuned {folder}`.",
    ]
    body = {"defaults": [planner, "_self_"], **nested(dict(results["best_params"]))}
    comment = "".join(f"# {line}\n" for line in header)
    return planner, comment + yaml.safe_dump(body, sort_keys=False)


def shipped_planners() -> Path:
    """The `planner` group's folder of the shipped configs (the checkout's conf/planner)."""
    shipped = config_path()
    if shipped.startswith("pkg://"):
        return Path(str(importlib.resources.files("troop.conf") / "planner"))
    return Path(shipped) / "planner"


def write_tuned(folder: Path, out: Path | None) -> Path:
    """Write the tuned config of the tuning in `folder`; its path. Raises UserError."""
    planner, text = tuned_text(folder)
    safe_name(planner, "planner")
    path = out if out is not None else shipped_planners() / f"{planner}_tuned.yaml"
    try:
        write_atomically(path, lambda partial: partial.write_text(text))
    except OSError as error:
        raise UserError(f"{path}: cannot write it ({error.strerror or error})") from None
    return path


def refuse(message: str) -> NoReturn:
    raise UserError(f"{message} (see --help)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m troop.tuned",
        description="Write a tuning's best parameters as conf/planner/<planner>_tuned.yaml.",
    )
    parser.error = refuse  # type: ignore[method-assign]
    parser.add_argument("folder", type=Path, help="the tuning's folder (hydra.sweep.dir)")
    parser.add_argument("--out", type=Path, help="write this file instead")
    try:
        args = parser.parse_args(argv)
        path = write_tuned(args.folder, args.out)
    except UserError as error:
        print(f"troop: error: {error}", file=sys.stderr)
        return 2
    print(f"{path}: python -m troop.run planner={path.stem} runs it")  # (--config-dir elsewhere)
    return 0
