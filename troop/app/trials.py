"""A tuning's trials: what each one runs, its record (trial.json), and the checks before the first.

A trial's runs are those of `python -m troop.run` for each tuning scenario, composed from the
command's and the trial's overrides with the tuned planner pinned (a scenario that picks its own
planner, as passino does, does not replace it) and the scenario set from tune.scenarios.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from hydra import compose
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from troop.app.configs import load_config, unbuilt
from troop.app.preflight import check_folder, one_line
from troop.config.rules import validate
from troop.config.schema import Config
from troop.config.tuning import TuneConfig
from troop.core.judge import run_seeds
from troop.core.objective import Score, score
from troop.errors import UserError

TRIAL_FILE = "trial.json"  # in each trial's folder: its overrides, state and score
TUNING_FILE = "tuning.json"  # in the tuning's folder: its command, planner, trials, seeds
RESULTS_FILE = "optimization_results.yaml"  # written by Hydra's Optuna sweeper at the end
PINNED = ("planner", "scenario")  # the config groups a trial sets itself
ABSENT = object()  # OmegaConf.select's answer for a key the config does not have


def groups(overrides: list[str]) -> list[str]:
    """The key or config group each override sets (`planner=paper`: planner)."""
    return [o.key_or_group for o in OverridesParser.create().parse_overrides(overrides)]


def tune_keys(cfg: DictConfig) -> TuneConfig:
    """The checked `tune` keys of a composed tuning config (the rest is checked per scenario:
    the composed config's own scenario is the default one, not a tuning scenario)."""
    try:
        tune = OmegaConf.to_object(cfg.tune)
    except OmegaConfBaseException as error:
        raise UserError(unbuilt(error)) from None
    assert isinstance(tune, TuneConfig)
    validate(tune, "tune")
    return tune


def scenario_overrides(overrides: list[str], planner: str, scenario: str) -> list[str]:
    """The overrides of the `python -m troop.run` that one tuning scenario's runs are."""
    kept = [o for o, key in zip(overrides, groups(overrides), strict=True) if key not in PINNED]
    return [*kept, f"planner={planner}", f"scenario={scenario}"]


def scenario_config(config_name: str, overrides: list[str], planner: str, scenario: str) -> Config:
    """The checked config of one tuning scenario's runs. Raises UserError."""
    try:
        cfg = compose(config_name, scenario_overrides(overrides, planner, scenario))
    except Exception as error:  # Hydra's composition errors, as one line
        message = one_line(error)
        if message is None:
            raise
        raise UserError(f"scenario={scenario}: {message}") from None
    return load_config(cfg)


def trial_score(cfg: DictConfig, config_name: str, overrides: list[str], planner: str) -> Score:
    """Run every tuning scenario on every tuning seed in memory and score the verdicts.
    Raises UserError."""
    tune = tune_keys(cfg)
    seeds = range(tune.seeds.first, tune.seeds.first + tune.seeds.count)
    configs = [scenario_config(config_name, overrides, planner, s) for s in tune.scenarios]
    return score([run_seeds(config, seeds) for config in configs])


def scored_trial(number: int, overrides: list[str], trial: Score) -> dict[str, Any]:
    """The record of a trial that ran (path_ratio null: no vehicle arrived)."""
    ratio = None if math.isinf(trial.path_ratio) else trial.path_ratio
    values = {"objective": trial.objective, "success": trial.success, "path_ratio": ratio}
    return {
        "trial": number,
        "state": "complete",
        "overrides": overrides,
        "runs": trial.runs,
        **values,
    }


def failed_trial(number: int, overrides: list[str], reason: str) -> dict[str, Any]:
    """The record of a trial whose values broke a rule."""
    return {"trial": number, "state": "failed", "overrides": overrides, "error": reason}


def trial_records(folder: Path) -> list[dict[str, Any]]:
    """Every trial record of the tuning in `folder`, by trial number."""
    records = [json.loads(path.read_text()) for path in folder.glob(f"*/{TRIAL_FILE}")]
    return sorted(records, key=lambda record: int(record["trial"]))


def every_trial_failed(folder: Path) -> bool:
    """Every trial that started in `folder` failed on its values (a trial that raised, a bug,
    has a folder but no record)."""
    started = list(folder.glob("*/.hydra"))
    records = trial_records(folder)
    return bool(started) and len(records) == len(started) and not best_record(records)


def best_record(records: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The complete trial of the highest objective (the first of equals, as Optuna's)."""
    complete = [r for r in records if r["state"] == "complete"]
    return max(complete, key=lambda r: r["objective"], default=None)


def check_tuning_arguments(overrides: list[str]) -> None:
    """Refuse what a tuning sets itself, before Hydra composes (`scenario=passino` would pick
    passino's planner, and its search space). Raises UserError."""
    for key, instead in (("scenario", "tune.scenarios=[NAME,...]"), ("seed", "tune.seeds")):
        if key in groups(overrides):
            raise UserError(f"{key}: a tuning runs {instead}; it takes no {key}=")


def check_tuning(config: DictConfig, config_name: str) -> dict[str, Any]:
    """Check a tuning before its first trial (its folder, its fixed values on every scenario,
    the keys it searches) and describe it. Raises UserError."""
    folder = Path(config.hydra.sweep.dir)
    check_folder(folder, "hydra.sweep.dir")
    if (folder / RESULTS_FILE).exists() or list(folder.glob(f"*/{TRIAL_FILE}")):
        raise UserError(f"hydra.sweep.dir: {folder} holds an earlier tuning; choose another")
    overrides = [str(o) for o in config.hydra.overrides.task]
    parsed = OverridesParser.create().parse_overrides(overrides)
    fixed = [str(o.input_line) for o in parsed if not o.is_sweep_override()]
    searched = [*(config.hydra.sweeper.params or {})]
    searched += [o.key_or_group for o in parsed if o.is_sweep_override()]
    base = compose(config_name, fixed)
    planner = str(config.hydra.runtime.choices.planner)
    for key in searched:
        if OmegaConf.select(base, key, default=ABSENT) is ABSENT:
            raise UserError(f"{key}: not a key of planner={planner}; a tuning cannot search it")
    tune = tune_keys(base)
    for scenario in tune.scenarios:
        scenario_config(config_name, fixed, planner, scenario)
    return describe(config, planner, tune, searched)


def describe(
    config: DictConfig, planner: str, tune: TuneConfig, searched: list[str]
) -> dict[str, Any]:
    """What tuning.json says of a tuning (besides its command)."""
    sweeper = config.hydra.sweeper
    sampler = str(sweeper.sampler._target_).rpartition(".")[2]
    seed = OmegaConf.select(sweeper, "sampler.seed", default=None)
    return {
        "planner": planner,
        "trials": int(sweeper.n_trials),
        "sampler": sampler if seed is None else f"{sampler} seed {seed}",
        "seeds": [tune.seeds.first, tune.seeds.first + tune.seeds.count - 1],
        "scenarios": list(tune.scenarios),
        "searched": searched,
    }


def tuning_line(about: dict[str, Any], folder: Path) -> str:
    """The line a tuning starts with."""
    first, last = about["seeds"]
    return (
        f"tuning planner={about['planner']} in {folder}: {about['trials']} trials, each "
        f"seeds {first}..{last} on {', '.join(about['scenarios'])}"
    )


def summary(folder: Path) -> str:
    """The line a tuning ends with: its trials, its best, what to do next."""
    records = trial_records(folder)
    failed = sum(r["state"] == "failed" for r in records)
    best = best_record(records)
    assert best is not None  # (with none, the sweeper stops the tuning before it ends)
    return (
        f"tuning {folder}: {len(records)} trials ({failed} failed); best trial {best['trial']}: "
        f"{values_text(best)}; `python -m troop.tuned {folder}` writes its planner config"
    )


def values_text(record: dict[str, Any]) -> str:
    """A complete trial's figures in words."""
    ratio = "none arrived" if record["path_ratio"] is None else f"{record['path_ratio']:.4f}"
    return (
        f"objective {record['objective']:.6f} (success {record['success']:.3f}, "
        f"mean path ratio {ratio})"
    )
