"""The tuning command: `python -m troop.tune planner=NAME`, Hydra's Optuna sweeper over the
planner's shipped search space (conf/tune/space/NAME.yaml, picked by the planner's name).

python -m troop.tune planner=paper
python -m troop.tune planner=paper hydra.sweeper.n_trials=10 tune.seeds.count=20
python -m troop.tuned outputs/tune/paper/DATE     # the best trial as conf/planner/paper_tuned.yaml

Every trial runs, in memory, exactly the runs `python -m troop.run planner=NAME scenario=S
seed=k OVERRIDES` would for each S in tune.scenarios and k in tune.seeds (OVERRIDES: the
command's and the trial's), and returns their objective (troop.core.objective). A trial whose
values break a rule is a failed trial: one line, and the tuning goes on (troop.app.trials).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

import hydra
import optuna
from hydra._internal.utils import get_args_parser
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from troop.app import signals
from troop.app.cli import fail, say
from troop.app.configs import config_path, user_configs_first
from troop.app.preflight import check_arguments, one_line, refuse
from troop.app.trials import (
    TRIAL_FILE,
    TUNING_FILE,
    check_tuning,
    check_tuning_arguments,
    every_trial_failed,
    failed_trial,
    scored_trial,
    summary,
    trial_score,
    tuning_line,
    values_text,
)
from troop.atomic import write_json
from troop.config.tuning import TuningConfig
from troop.errors import UserError

ConfigStore.instance().store(name="tuning_schema", node=TuningConfig)
MULTIRUN = {"-m", "--multirun"}


class TuningCallbacks(Callback):
    """Check the tuning before its first trial; say how it went after its last."""

    folder: Path | None = None  # the tuning this process started

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        HydraConfig.instance().set_config(config)  # sweep.dir names ${hydra:runtime.choices...}
        try:
            about = check_tuning(config, kwargs.get("config_name") or "tune")
        except Exception as error:  # Hydra would turn an exception here into a warning
            message = one_line(error)
            if message is None:
                raise
            refuse(message)
        folder = Path(config.hydra.sweep.dir)
        folder.mkdir(parents=True, exist_ok=True)
        argv = [arg for arg in sys.argv[1:] if arg not in MULTIRUN]
        write_json(folder / TUNING_FILE, {"argv": argv, **about})
        TuningCallbacks.folder = folder
        optuna.logging.set_verbosity(optuna.logging.WARNING)  # not "A new study created ..."
        signals.started()
        print(tuning_line(about, folder), flush=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        if TuningCallbacks.folder is not None:
            print(summary(TuningCallbacks.folder), flush=True)


@hydra.main(version_base="1.3", config_path=config_path(), config_name="tune")
def main(cfg: DictConfig) -> float | None:
    """One trial: its objective, or None (a failed trial) when its values break a rule."""
    job = HydraConfig.get()
    out_dir = Path(job.runtime.output_dir)
    overrides = list(job.overrides.task)
    planner = str(job.runtime.choices["planner"])
    started = time.perf_counter()
    try:
        trial = trial_score(cfg, str(job.job.config_name), overrides, planner)
    except UserError as error:
        write_json(out_dir / TRIAL_FILE, failed_trial(job.job.num, overrides, str(error)))
        say(f"troop: trial {job.job.num} failed: {error}")
        return None  # not a number: the sweeper tells Optuna the trial failed (tune.yaml)
    record = scored_trial(job.job.num, overrides, trial)
    write_json(out_dir / TRIAL_FILE, record)
    seconds = time.perf_counter() - started
    print(f"trial {job.job.num}: {values_text(record)} in {seconds:.1f} s", flush=True)
    return trial.objective


def entry() -> None:
    """The command: the tuning, and its errors as one `troop: error:` line."""
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra's errors reach here as exceptions
    user_configs_first()
    if not MULTIRUN & set(sys.argv[1:]):
        sys.argv.insert(1, "--multirun")  # a tuning is a sweep (of the sweeper's trials)
    try:
        check_arguments(sys.argv[1:])
        check_tuning_arguments(get_args_parser().parse_args(sys.argv[1:]).overrides)
        main()
    except KeyboardInterrupt as caught:
        error = signals.as_raised(caught)
        where = TuningCallbacks.folder
        trials = f"; its finished trials are in {where}" if where else ""
        fail(f"tuning interrupted{signals.named(error)}{trials}", signals.exit_status(error))
    except Exception as error:
        folder = TuningCallbacks.folder
        if folder is not None and every_trial_failed(folder):  # Optuna has no best trial
            fail(f"tuning {folder}: every trial failed (see above); nothing to choose from", 1)
        message = one_line(error)
        if message is None:
            raise
        fail(message)
