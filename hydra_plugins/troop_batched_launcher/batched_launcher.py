"""`hydra/launcher=batched`: the jobs of a sweep that differ only in their seed run as one
batched simulation in this process, each job's folder as the basic launcher writes it
(troop.app.batched). Hydra imports this module when it scans its plugins: numpy and troop's
simulator load only once jobs run. (No postponed annotations: Hydra executes the module
without registering it, and a dataclass then cannot resolve them.)"""

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

from hydra.core.config_loader import ConfigLoader
from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


@dataclass
class BatchedLauncherConf:
    _target_: str = "hydra_plugins.troop_batched_launcher.batched_launcher.BatchedLauncher"
    batch_size: int = 256  # worlds stepped together at most (each holds its open recorders)


ConfigStore.instance().store(
    group="hydra/launcher", name="batched", node=BatchedLauncherConf, provider="troop"
)


class BatchedLauncher(Launcher):
    def __init__(self, batch_size: int = 256) -> None:
        self.batch_size = batch_size
        self.setup_with: tuple[HydraContext, TaskFunction, DictConfig] | None = None

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        from troop.app.batched import SeedGroups
        from troop.errors import ConfigError

        if self.batch_size < 1:
            raise ConfigError("hydra.launcher.batch_size", "at least 1", self.batch_size)
        if not isinstance(hydra_context.config_loader, SeedGroups):  # shared with the sweeper
            hydra_context.config_loader = cast(
                ConfigLoader, SeedGroups(hydra_context.config_loader)
            )
        self.setup_with = (hydra_context, task_function, config)

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> Sequence[JobReturn]:
        from troop.app.batched import Launch, launch

        assert self.setup_with is not None
        return launch(Launch(*self.setup_with), job_overrides, initial_job_idx, self.batch_size)
