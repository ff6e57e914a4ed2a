"""`hydra/launcher=batched`: a sweep's jobs that differ only in their seed run as one batch.

The launcher (hydra_plugins/troop_batched_launcher) hands its jobs here. Jobs whose overrides
are the same but for `seed=` form a group: the first job's config is composed by Hydra, the
others' are that config with their own seed and overrides (what Hydra would compose for them).
Each job goes through what Hydra's `run_job` does (its folder, .hydra/, run.log, callbacks),
split around the batch: `begin_job` before it, `end_job` when the job's run has ended. A group
of one job, or one whose jobs change directory or environment, runs job by job as with the
basic launcher.
"""

from __future__ import annotations

import copy
import importlib.util
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.utils import (
    JobReturn,
    JobRuntime,
    JobStatus,
    _flush_loggers,
    configure_log,
    run_job,
    setup_globals,
)
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict, read_write
from omegaconf._utils import get_omega_conf_dumper

SEED = "seed"
PLUGIN = "hydra_plugins.troop_batched_launcher"


def expose_plugin() -> None:
    """Let Hydra's plugin scan find the launcher in an editable install too: there its package
    comes through an import hook that pkgutil (which Hydra scans with) cannot list, so its
    folder joins the namespace's path (a plain list from then on). Nothing changes when it is
    installed in site-packages' hydra_plugins."""
    import hydra_plugins

    spec = importlib.util.find_spec(PLUGIN)
    if spec is None or spec.origin is None:
        return
    folder = str(Path(spec.origin).parent.parent)
    if folder not in list(hydra_plugins.__path__):
        hydra_plugins.__path__ = [*hydra_plugins.__path__, folder]


def group_key(overrides: Sequence[str]) -> tuple[int, tuple[str, ...]] | None:
    """A job's overrides without its one `seed=` override, and where that was (None: it has
    no seed override, or more than one)."""
    parsed = OverridesParser.create().parse_overrides(list(overrides))
    seeds = [i for i, o in enumerate(parsed) if o.key_or_group == SEED and o.package is None]
    if len(seeds) != 1:
        return None
    return seeds[0], tuple(o for i, o in enumerate(overrides) if i != seeds[0])


def seed_groups(job_overrides: Sequence[Sequence[str]]) -> list[list[int]]:
    """Job indices grouped by `group_key` (in the order of their first job); a job without a
    key is a group of its own."""
    groups: dict[Any, list[int]] = {}
    for index, overrides in enumerate(job_overrides):
        key = group_key(overrides)
        groups.setdefault(("alone", index) if key is None else key, []).append(index)
    return list(groups.values())


class SeedGroups:
    """The sweep's config loader, composing one job of each seed group: the others are derived
    from it (`job_config`). The launcher puts it in the HydraContext it shares with the sweeper,
    whose check that every job composes then costs a seed's check instead of a composition
    (what it gets back is a scratch config of the job's group: it only checks)."""

    def __init__(self, loader: Any) -> None:
        self.loader = loader
        self.composed: dict[Any, tuple[DictConfig, DictConfig]] = {}  # group: (base, scratch)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.loader, name)

    def load_sweep_config(self, master_config: DictConfig, sweep_overrides: list[str]) -> Any:
        key = group_key(sweep_overrides)
        if key is None:
            return self.loader.load_sweep_config(master_config, sweep_overrides)
        held = self.composed.get((id(master_config), key))
        if held is None:
            return copy.deepcopy(self.base(master_config, sweep_overrides))
        scratch = held[1]
        seed = OverridesParser.create().parse_override(sweep_overrides[key[0]])
        try:
            OmegaConf.update(scratch, SEED, seed.value(), merge=True)
        except Exception:  # a bad seed: Hydra's composition says what is wrong, as it would
            return self.loader.load_sweep_config(master_config, sweep_overrides)
        return scratch

    def base(self, master_config: DictConfig, overrides: Sequence[str]) -> DictConfig:
        """The composed config of the first job of `overrides`' group (not to be changed)."""
        key = (id(master_config), group_key(overrides))
        if key not in self.composed:
            base = self.loader.load_sweep_config(master_config, list(overrides))
            self.composed[key] = (base, copy.deepcopy(base))
        return self.composed[key][0]

    def job(self, master_config: DictConfig, overrides: Sequence[str], index: int) -> DictConfig:
        """The composed config of the job of `overrides`, its id and num `index`."""
        if group_key(overrides) is None:
            config = self.loader.load_sweep_config(master_config, list(overrides))
            with open_dict(config):
                config.hydra.job.id = config.hydra.job.num = index
            return config
        return job_config(self.base(master_config, overrides), overrides, index)


def job_config(base: DictConfig, overrides: Sequence[str], index: int) -> DictConfig:
    """`base` (the composed config of a job of the same group) as Hydra composes it for a job
    with these overrides: its seed, its task overrides, its override_dirname; id and num."""
    config = copy.deepcopy(base)
    parsed = OverridesParser.create().parse_overrides(list(overrides))
    app = [o for o in parsed if not o.is_hydra_override()]
    seed = next(o for o in app if o.key_or_group == SEED)
    OmegaConf.update(config, SEED, seed.value(), merge=True)
    dirname = config.hydra.job.config.override_dirname
    with open_dict(config):
        config.hydra.overrides.task = [o.input_line for o in app]
        lines = sorted(str(o.input_line) for o in app if o.key_or_group not in dirname.exclude_keys)
        config.hydra.job.override_dirname = dirname.item_sep.join(lines).replace(
            "=", dirname.kv_sep
        )
        config.hydra.job.id = index
        config.hydra.job.num = index
    return config


@dataclass
class Launch:
    """What the launcher was set up with."""

    context: HydraContext
    task_function: TaskFunction
    config: DictConfig  # the sweep's


def launch(
    setup: Launch, job_overrides: Sequence[Sequence[str]], initial_job_idx: int, batch_size: int
) -> list[JobReturn]:
    """Hydra's Launcher.launch: every job, its JobReturn in the order given."""
    setup_globals()
    config = setup.config
    configure_log(config.hydra.hydra_logging, config.hydra.verbose)
    Path(str(config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
    returns: dict[int, JobReturn] = {}
    loader = setup.context.config_loader
    assert isinstance(loader, SeedGroups)  # the launcher's setup put it there
    for group in seed_groups(job_overrides):
        for start in range(0, len(group), batch_size):
            indices = group[start : start + batch_size]
            configs = [loader.job(config, job_overrides[i], initial_job_idx + i) for i in indices]
            returns.update(zip(indices, run_group(setup, configs), strict=True))
    return [returns[i] for i in range(len(job_overrides))]


def batchable_jobs(configs: Sequence[DictConfig]) -> bool:
    """Jobs that the batch can run in this process, side by side: more than one, none of
    which changes directory or sets its environment."""
    hydra = configs[0].hydra
    return len(configs) > 1 and not hydra.job.chdir and not hydra.job.env_set


def run_group(setup: Launch, configs: Sequence[DictConfig]) -> list[JobReturn]:
    """The jobs of a group (configs of one group), batched when they can be."""
    if not batchable_jobs(configs):
        return [run_alone(setup, config) for config in configs]
    from troop.app.batched_runs import BatchJob, begin, run_batch  # numpy: once jobs run
    from troop.app.session import Prepared

    returns: dict[int, JobReturn] = {}
    jobs: list[BatchJob] = []
    like: Prepared | None = None
    for position, config in enumerate(configs):
        begun = begin_job(setup, config)

        def done(outcome: str, position: int = position, begun: Begun = begun) -> None:
            returns[position] = end_job(setup, begun, outcome)

        job = BatchJob(
            begun.task_cfg,
            Path(config.hydra.runtime.output_dir),
            config.hydra.job.override_dirname or "defaults",
            done,
        )
        begin(job, like)
        like = like or job.prepared  # the others take its checked config
        jobs.append(job)
    run_batch(jobs)
    return [returns[i] for i in range(len(configs))]


def run_alone(setup: Launch, config: DictConfig) -> JobReturn:
    """One job as the basic launcher runs it."""
    job_return = run_job(
        hydra_context=setup.context,
        task_function=setup.task_function,
        config=config,
        job_dir_key="hydra.sweep.dir",
        job_subdir_key="hydra.sweep.subdir",
    )
    configure_log(setup.config.hydra.hydra_logging, setup.config.hydra.verbose)
    return job_return


@dataclass
class Begun:
    """A job between `begin_job` and `end_job`."""

    config: DictConfig  # with Hydra's section
    task_cfg: DictConfig  # without
    ret: JobReturn


def begin_job(setup: Launch, config: DictConfig) -> Begun:
    """Hydra's run_job up to the task: the output folder, the job's logging (run.log), .hydra/
    and on_job_start. Hydra's section is copied once (run_job copies it three times), the task's
    config alone (run_job copies the whole config, then drops Hydra's section)."""
    previous = HydraConfig.instance().cfg
    HydraConfig.instance().set_config(config)
    hydra_cfg = HydraConfig.instance().cfg  # a copy of its own, again the job's in end_job
    assert isinstance(hydra_cfg, DictConfig)
    output_dir = os.path.join(
        str(OmegaConf.select(config, "hydra.sweep.dir")),
        str(OmegaConf.select(config, "hydra.sweep.subdir")),
    )
    for runtime in (config.hydra.runtime, hydra_cfg.hydra.runtime):
        with read_write(runtime), open_dict(runtime):
            runtime.output_dir = os.path.abspath(output_dir)
    ret = JobReturn()
    task_cfg = task_config(config)
    ret.cfg = task_cfg
    ret.hydra_cfg = hydra_cfg
    ret.overrides = OmegaConf.to_container(config.hydra.overrides.task)
    Path(output_dir).mkdir(parents=True, exist_ok=True)
    ret.working_dir = os.getcwd()
    configure_log(config.hydra.job_logging, config.hydra.verbose)
    if config.hydra.output_subdir is not None:
        hydra_output = Path(config.hydra.runtime.output_dir) / Path(config.hydra.output_subdir)
        save_yaml(task_cfg, "config.yaml", hydra_output)
        save_yaml(hydra_cfg, "hydra.yaml", hydra_output)
        save_yaml(config.hydra.overrides.task, "overrides.yaml", hydra_output)
    setup.context.callbacks.on_job_start(config=config, task_function=setup.task_function)
    HydraConfig.instance().cfg = previous
    return Begun(config, task_cfg, ret)


def task_config(config: DictConfig) -> DictConfig:
    """A copy of `config` without Hydra's section, as run_job's, that does not copy that
    section (the copy meets an empty stand-in for it, then drops it)."""
    stand_in = {id(config._get_node("hydra")): DictConfig({})}
    task_cfg = copy.deepcopy(config, stand_in)
    with read_write(task_cfg), open_dict(task_cfg):
        del task_cfg["hydra"]
    return task_cfg


class YamlDumper(yaml.CDumper):
    """OmegaConf's YAML dumper (its quoting of strings) on libyaml's emitter: the same text."""


YamlDumper.add_representer(str, get_omega_conf_dumper().str_representer)  # type: ignore[arg-type]


def save_yaml(cfg: Any, filename: str, folder: Path) -> None:
    """Hydra's _save_config: `cfg` as OmegaConf.to_yaml writes it, into `folder`/`filename`."""
    container = OmegaConf.to_container(cfg, enum_to_str=True)
    text = yaml.dump(
        container, default_flow_style=False, allow_unicode=True, sort_keys=False, Dumper=YamlDumper
    )
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / filename, "w", encoding="utf-8") as file:
        file.write(text)


def end_job(setup: Launch, begun: Begun, outcome: str) -> JobReturn:
    """Hydra's run_job from the task's end: the outcome in run.log (and a progress line on a
    terminal, as `troop.app.jobs` writes them), on_job_end."""
    from troop.app.jobs import report

    config, ret = begun.config, begun.ret
    previous = HydraConfig.instance().cfg
    HydraConfig.instance().cfg = ret.hydra_cfg  # type: ignore[assignment]  # begin_job's
    configure_log(config.hydra.job_logging, config.hydra.verbose)
    report(
        Path(config.hydra.runtime.output_dir),
        config.hydra.job.override_dirname or "defaults",
        outcome,
    )
    ret.return_value = None
    ret.status = JobStatus.COMPLETED
    ret.task_name = JobRuntime.instance().get("name")
    _flush_loggers()
    setup.context.callbacks.on_job_end(config=config, job_return=ret)
    HydraConfig.instance().cfg = previous
    configure_log(setup.config.hydra.hydra_logging, setup.config.hydra.verbose)
    return ret
