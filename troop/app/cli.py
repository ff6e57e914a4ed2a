"""The command: `python -m troop.run` (or `troop`), Hydra's app around one run or a sweep.

python -m troop.run scenario=two_groups seed=3
python -m troop.run -m seed='range(0,50)' planner.n_directions=36,72
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import NoReturn

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from troop.app import signals
from troop.app.configs import config_path, user_configs_first
from troop.app.preflight import check_arguments, discard_refused, one_line
from troop.app.sweep import SweepCallbacks, finish_sweep
from troop.errors import UserError
from troop.log_contract import LOG_FILE


def fail(message: str, code: int = 2) -> NoReturn:
    print(f"troop: error: {message}", file=sys.stderr)
    sys.exit(code)


@hydra.main(version_base="1.3", config_path=config_path(), config_name="config")
def main(cfg: DictConfig) -> None:
    from troop.app.jobs import run_job  # numpy, scipy: only once the config is composed
    from troop.app.session import run

    signals.started()  # the loop finishes run.mcap on Ctrl-C from here on
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        if HydraConfig.get().mode is RunMode.MULTIRUN:
            run_job(cfg, out_dir)
        else:
            run(cfg, out_dir)
    except UserError as error:
        if HydraConfig.get().mode is not RunMode.MULTIRUN:
            discard_refused(out_dir)  # leave no run folder behind
        fail(str(error))
    except KeyboardInterrupt:
        log = out_dir / LOG_FILE
        if not log.exists():
            fail("interrupted before the run started; no run.mcap written", 130)
        fail(f"interrupted; {log} is finished and marked incomplete", 130)


def entry() -> None:
    """The command: Hydra's app, and the aggregate of a sweep however it ended.

    Hydra's own errors (composition, overrides, search path) reach here as exceptions
    (HYDRA_FULL_ERROR, unless the user set it) and leave as one `troop: error:` line, status 2.
    """
    debugging = "HYDRA_FULL_ERROR" in os.environ  # the user's: Hydra's full tracebacks
    os.environ["HYDRA_FULL_ERROR"] = "1"
    user_configs_first()
    try:
        check_arguments(sys.argv[1:])
        main()
    except KeyboardInterrupt:
        finish_sweep(failures_exit=False)
        fail("sweep interrupted; run the same command again to finish it", 130)
    except Exception as error:
        message = None if debugging and not isinstance(error, UserError) else one_line(error)
        if message is None:
            finish_sweep(failures_exit=False)
            raise
        if SweepCallbacks.sweep_dir and not any(SweepCallbacks.sweep_dir.glob("*/.hydra")):
            SweepCallbacks.sweep_dir = None  # refused before any job ran: nothing to aggregate
        finish_sweep(failures_exit=False)
        fail(message)
    except BaseException:
        finish_sweep(failures_exit=False)
        raise
    finish_sweep()
