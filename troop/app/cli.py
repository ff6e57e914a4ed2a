"""The command: `python -m troop.run` (or `troop`), Hydra's app around one run or a sweep.

python -m troop.run scenario=two_groups seed=3
python -m troop.run -m seed='range(0,50)' planner.n_directions=36,72
"""

from __future__ import annotations

import os
import sys
import warnings
from contextlib import suppress
from pathlib import Path
from typing import NoReturn

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from troop.app import signals
from troop.app.batched import expose_plugin
from troop.app.configs import config_path, user_configs_first
from troop.app.preflight import check_arguments, discard_refused, one_line
from troop.app.sweep import SweepCallbacks, finish_sweep
from troop.errors import UserError
from troop.log_contract import COMPLETE, DONE_FILE, LOG_FILE
from troop.record.mcap.recorder import logged_status

signals.take_over_pool_worker()  # a joblib worker unpickling its first job imports this


def fail(message: str, code: int = 2) -> NoReturn:
    say(f"troop: error: {message}")
    sys.exit(code)


def say(line: str) -> None:
    """A line on stderr, unless it has gone (the terminal closed: SIGHUP)."""
    with suppress(OSError):
        print(line, file=sys.stderr, flush=True)


@hydra.main(version_base="1.3", config_path=config_path(), config_name="config")
def main(cfg: DictConfig) -> None:
    from troop.app.jobs import run_job  # numpy, scipy: only once the config is composed
    from troop.app.session import run

    signals.started()  # the loop finishes run.mcap on a signal from here on
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    sweep = HydraConfig.get().mode is RunMode.MULTIRUN
    try:
        if sweep:
            run_job(cfg, out_dir)
        else:
            run(cfg, out_dir)
    except UserError as error:
        if HydraConfig.get().mode is not RunMode.MULTIRUN:
            discard_refused(out_dir)  # leave no run folder behind
        fail(str(error))
    except KeyboardInterrupt as error:  # SIGINT, SIGTERM or SIGHUP (signals.Interrupted)
        with signals.ignored():  # the same signal again (from a terminal and a sweep) waits
            report_interrupt(error, out_dir)
        if sweep:
            raise  # the sweep stops: entry() aggregates it and says so
        sys.exit(signals.exit_status(error))
    finally:
        signals.end_job()


def report_interrupt(error: KeyboardInterrupt, out_dir: Path) -> None:
    """One line: what the interrupted run left behind (a worker process exits after it)."""
    log, signal = out_dir / LOG_FILE, signals.named(error)
    if (out_dir / DONE_FILE).exists():
        message = f"interrupted{signal} after the run ended; its folder is complete"
    elif not log.exists():
        message = f"interrupted{signal} before the run started; no run.mcap written"
    elif logged_status(log) == COMPLETE:
        message = f"interrupted{signal} while finishing; {log} is complete, run.json not written"
    else:
        message = f"interrupted{signal}; {log} is finished and marked incomplete"
    if signals.in_worker():
        signals.end_worker(f"troop: error: {message}", signals.exit_status(error))
    say(f"troop: error: {message}")


SCHEMA_MATCHED = r"(?s).*'hydra/launcher/submitit_(slurm|local)' is validated against ConfigStore"


def quiet_launcher_schemas() -> None:
    """troop's hydra/launcher/submitit_*.yaml are typed by the submitit plugin's schemas of the
    same names: Hydra 1.3 merges them (and warns that 1.2 would not; troop pins 1.3)."""
    warnings.filterwarnings("ignore", message=SCHEMA_MATCHED, category=UserWarning)


def entry() -> None:
    """The command: Hydra's app, and the aggregate of a sweep however it ended.

    Hydra's own errors (composition, overrides, search path) reach here as exceptions
    (HYDRA_FULL_ERROR, unless the user set it) and leave as one `troop: error:` line, status 2.
    """
    debugging = "HYDRA_FULL_ERROR" in os.environ  # the user's: Hydra's full tracebacks
    os.environ["HYDRA_FULL_ERROR"] = "1"
    expose_plugin()  # before Hydra's first plugin scan
    user_configs_first()
    quiet_launcher_schemas()
    try:
        check_arguments(sys.argv[1:])
        main()
    except KeyboardInterrupt as caught:  # outside a run: between a sweep's jobs, or after the run
        interrupted(caught)
    except Exception as error:
        behind = signals.interrupt_behind(error)
        if behind is not None:  # a library's cleanup failed on the way out of the interrupt
            interrupted(behind)
        message = None if debugging and not isinstance(error, UserError) else one_line(error)
        if message is None:
            finish(failures_exit=False)
            raise
        if SweepCallbacks.sweep_dir and not any(SweepCallbacks.sweep_dir.glob("*/.hydra")):
            SweepCallbacks.sweep_dir = None  # refused before any job ran: nothing to aggregate
        finish(failures_exit=False)
        fail(message)
    except BaseException:
        finish(failures_exit=False)
        raise
    finish()


def interrupted(caught: KeyboardInterrupt) -> NoReturn:
    """A signal outside a run (between a sweep's jobs, or after the run): one line, and the
    sweep's aggregate of what it finished."""
    error = signals.as_raised(caught)
    code = signals.exit_status(error)
    if SweepCallbacks.sweep_dir is None:  # a single run that had ended: run.json is written
        fail(f"interrupted{signals.named(error)} after the run ended; its folder is complete", code)
    finish(failures_exit=False)
    fail(f"sweep interrupted{signals.named(error)}; run the same command again to finish it", code)


def finish(failures_exit: bool = True) -> None:
    """The sweep's aggregate (if this process ran a sweep); a signal during it ends it."""
    folder = SweepCallbacks.sweep_dir
    try:
        finish_sweep(failures_exit)
    except KeyboardInterrupt as error:
        message = f"interrupted{signals.named(error)} while aggregating the sweep"
        tables = f"python -m pipelines.aggregate {folder} makes its tables"
        fail(f"{message}; {tables}", signals.exit_status(error))
