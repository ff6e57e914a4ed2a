"""Sweeps through Hydra's submitit launcher (`hydra/launcher=submitit_slurm`, `submitit_local`;
the `slurm` extra): what troop checks and fills in before the launcher starts.

- The launcher must be installed (`pip install 'troop[slurm]'`), and for Slurm the machine must
  be able to submit (`sbatch` and `srun` on PATH): otherwise one line naming the launcher.
- A job that a signal interrupts (Slurm's SIGTERM on preemption, at a time limit, `scancel`)
  ends as any interrupted run does, its run.mcap finished and marked incomplete, and then
  returns to submitit instead of failing there (`interrupted`): the launcher waits for the
  other jobs, the aggregate lists it incomplete, and running the command again redoes it.
- `mem_gb: null` (troop's default) becomes troop's memory estimate of the sweep's run
  (`troop.app.budget`: the composed config before its swept values), times HEADROOM, in whole
  GB: Slurm kills a job that exceeds its request.
"""

from __future__ import annotations

import importlib.util
import math
import os
import shutil
import sys

from omegaconf import DictConfig, OmegaConf, open_dict

from troop.app import signals
from troop.app.budget import BASE, estimate
from troop.app.configs import load_config, task_config
from troop.errors import UserError

TARGETS = {  # the launcher's _target_ -> the option that names it
    "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher": "submitit_slurm",
    "hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher": "submitit_local",
}
PLUGIN = "hydra_plugins.hydra_submitit_launcher"
SLURM_COMMANDS = ("sbatch", "srun")  # submitit submits with sbatch and starts tasks with srun
HEADROOM = 1.5  # the request over the estimate (the estimate is of the large allocations)


def launcher_option(config: DictConfig) -> str | None:
    """`submitit_slurm` or `submitit_local` when the sweep uses one of them, else None."""
    choice = OmegaConf.select(config, "hydra.runtime.choices", default={}).get("hydra/launcher")
    target = str(OmegaConf.select(config, "hydra.launcher._target_", default=""))
    if choice in TARGETS.values():
        return str(choice)
    return TARGETS.get(target)


def check_launcher(option: str) -> None:
    """One line, before anything is written, if `option` cannot run here."""
    if importlib.util.find_spec(PLUGIN) is None:
        raise UserError(
            f"hydra/launcher={option}: Hydra's submitit launcher is not installed; "
            "pip install 'troop[slurm]'"
        )
    missing = [command for command in SLURM_COMMANDS if shutil.which(command) is None]
    if option == "submitit_slurm" and missing:
        raise UserError(
            f"hydra/launcher=submitit_slurm: no Slurm on this machine ({' and '.join(missing)} "
            "not on PATH); submit from the cluster's login node, or run the same jobs here "
            "with hydra/launcher=submitit_local"
        )


def memory_gb(task: DictConfig) -> int:
    """Whole GB to request for a run of the task config: HEADROOM x its estimate."""
    total = BASE + sum(term.bytes for term in estimate(load_config(task)))
    return max(1, math.ceil(HEADROOM * total / 2**30))


def prepare(config: DictConfig) -> None:
    """Check a submitit sweep's launcher and fill in its memory request (in place, before
    Hydra instantiates the launcher from `config`); nothing for other launchers."""
    option = launcher_option(config)
    if option is None:
        return
    check_launcher(option)
    if OmegaConf.select(config, "hydra.launcher.mem_gb", default=None) is None:
        with open_dict(config.hydra.launcher):
            config.hydra.launcher.mem_gb = memory_gb(task_config(config))


def in_job() -> bool:
    """Whether this process is a job that a submitit launcher started (local or on Slurm)."""
    return "SUBMITIT_EXECUTOR" in os.environ


def interrupted(caught: KeyboardInterrupt, job: str) -> str:
    """The outcome of a submitit job that a signal interrupted, said on stderr (its log says
    the rest: incomplete, and which signal)."""
    error = signals.as_raised(caught)
    print(
        f"troop: job {job} interrupted{signals.named(error)}; its run.mcap is finished and "
        "marked incomplete, and running the sweep again redoes it",
        file=sys.stderr,
        flush=True,
    )
    return f"interrupted{signals.named(error)}"
