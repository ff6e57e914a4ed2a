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
import dataclasses
import importlib.util
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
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

from troop.app.yaml_text import yaml_text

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


@lru_cache(maxsize=4096)
def parsed_overrides(overrides: tuple[str, ...]) -> tuple[Override, ...]:
    """A job's overrides parsed (once: the sweeper, the grouping and the job each ask). A job
    whose overrides are a parsed job's but for one `seed=<decimal>` gets that parse with its
    seed's value and text: what Hydra's parser gives it (one such parse costs about a ms)."""
    found = [i for i, line in enumerate(overrides) if SEED_LINE.fullmatch(line)]
    key = (found[0], overrides[: found[0]] + overrides[found[0] + 1 :]) if len(found) == 1 else None
    like = PARSED_BUT_SEED.get(key) if key is not None else None
    if key is not None and like is not None:
        i, line = key[0], overrides[key[0]]
        seed = dataclasses.replace(like[i], _value=int(line.partition("=")[2]), input_line=line)
        return (*like[:i], seed, *like[i + 1 :])
    parsed = tuple(OverridesParser.create().parse_overrides(list(overrides)))
    if key is not None and len(PARSED_BUT_SEED) < 4096:
        PARSED_BUT_SEED[key] = parsed
    return parsed


SEED_LINE = re.compile(r"seed=(0|[1-9][0-9]*)")  # an int in Hydra's grammar, and only that
PARSED_BUT_SEED: dict[tuple[int, tuple[str, ...]], tuple[Override, ...]] = {}  # by the rest


def group_key(overrides: Sequence[str]) -> tuple[int, tuple[str, ...]] | None:
    """A job's overrides without its one `seed=` override, and where that was (None: it has
    no seed override, or more than one)."""
    parsed = parsed_overrides(tuple(overrides))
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
        seed = parsed_overrides(tuple(sweep_overrides))[key[0]]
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


@dataclass(frozen=True)
class JobKeys:
    """What Hydra sets apart in the config of a job of a seed group."""

    seed: Any  # the seed override's value
    task: list[str]  # hydra.overrides.task
    override_dirname: str  # hydra.job.override_dirname
    number: int  # hydra.job.id and num

    def hydra(self) -> dict[str, Any]:
        """The job's keys in Hydra's section, by dotted path (its output_dir aside)."""
        return {
            "hydra.overrides.task": self.task,
            "hydra.job.override_dirname": self.override_dirname,
            "hydra.job.id": str(self.number),  # JobConf.id is a str
            "hydra.job.num": self.number,
        }


def job_keys(base: DictConfig, overrides: Sequence[str], number: int) -> JobKeys:
    """The per-job keys of the job of `overrides`, job number `number` (`base`: a composed
    config of its group)."""
    app = [o for o in parsed_overrides(tuple(overrides)) if not o.is_hydra_override()]
    seed = next(o for o in app if o.key_or_group == SEED)
    dirname = base.hydra.job.config.override_dirname
    lines = sorted(str(o.input_line) for o in app if o.key_or_group not in dirname.exclude_keys)
    joined = dirname.item_sep.join(lines).replace("=", dirname.kv_sep)
    return JobKeys(seed.value(), [str(o.input_line) for o in app], joined, number)


def job_config(base: DictConfig, overrides: Sequence[str], index: int) -> DictConfig:
    """`base` (the composed config of a job of the same group) as Hydra composes it for a job
    with these overrides: its seed, its task overrides, its override_dirname; id and num."""
    config = copy.deepcopy(base)
    keys = job_keys(base, overrides, index)
    OmegaConf.update(config, SEED, keys.seed, merge=True)
    with open_dict(config):
        for key, value in keys.hydra().items():
            OmegaConf.update(config, key, value, merge=False)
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
    for group in seed_groups(job_overrides):
        for start in range(0, len(group), batch_size):
            indices = group[start : start + batch_size]
            overrides = [job_overrides[i] for i in indices]
            numbers = [initial_job_idx + i for i in indices]
            returns.update(zip(indices, run_chunk(setup, overrides, numbers), strict=True))
    return [returns[i] for i in range(len(job_overrides))]


def run_chunk(
    setup: Launch, overrides: Sequence[Sequence[str]], numbers: Sequence[int]
) -> list[JobReturn]:
    """The jobs of one batch of a group (their overrides, their job numbers): from the
    group's template when it has one (`troop.app.seed_jobs`), else each composed."""
    from troop.app.seed_jobs import seed_template, start_seed_job

    loader = setup.context.config_loader
    assert isinstance(loader, SeedGroups)  # the launcher's setup put it there
    found = seed_template(setup, loader, overrides, numbers)
    if found is not None:
        template, keys = found
        return run_group(setup, [partial(start_seed_job, setup, template, k) for k in keys])
    configs = [loader.job(setup.config, o, n) for o, n in zip(overrides, numbers, strict=True)]
    if not batchable_jobs(configs):
        return [run_alone(setup, config) for config in configs]
    return run_group(setup, [partial(start_composed, setup, config) for config in configs])


def batchable_jobs(configs: Sequence[DictConfig]) -> bool:
    """Jobs that the batch can run in this process, side by side: more than one, none of
    which changes directory or sets its environment."""
    return len(configs) > 1 and side_by_side(configs[0])


def side_by_side(config: DictConfig) -> bool:
    """Whether jobs of `config`'s group can run in one process: none changes directory or
    sets its environment."""
    return not config.hydra.job.chdir and not config.hydra.job.env_set


@dataclass(frozen=True)
class Started:
    """A job whose folder is made as Hydra's run_job makes it, up to its task."""

    resolved: dict[str, Any]  # its resolved config
    composed: Callable[[], DictConfig]  # its composed config without Hydra's section
    out_dir: Path
    name: str  # its overrides, as its lines name it
    log_here: Callable[[], None]  # point the logging at its run.log (for its run's own lines)
    end: Callable[[str], JobReturn]  # run_job's end, given the job's outcome line


def run_group(setup: Launch, starts: Sequence[Callable[[], Started]]) -> list[JobReturn]:
    """Start each job of a group, then run them as one batch (troop.app.batched_runs)."""
    from troop.app.batched_runs import BatchJob, begin, run_batch  # numpy: once jobs run
    from troop.app.session import Prepared

    returns: dict[int, JobReturn] = {}
    jobs: list[BatchJob] = []
    like: Prepared | None = None
    for position, start in enumerate(starts):
        started = start()

        def done(outcome: str, position: int = position, end: Any = started.end) -> None:
            returns[position] = end(outcome)

        job = BatchJob(
            started.resolved,
            started.composed,
            started.out_dir,
            started.name,
            started.log_here,
            done,
        )
        begin(job, like)
        like = like or job.prepared  # the others take its checked config
        jobs.append(job)
    configure_log(setup.config.hydra.hydra_logging, setup.config.hydra.verbose)
    try:
        run_batch(jobs)  # each job's logging while its run ends: its run.log as run_job's
    finally:
        configure_log(setup.config.hydra.hydra_logging, setup.config.hydra.verbose)
    return [returns[i] for i in range(len(starts))]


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


def start_composed(setup: Launch, config: DictConfig) -> Started:
    """A job of its own composed config started (`begin_job`)."""
    from troop.app.configs import resolved_config

    begun = begin_job(setup, config)
    log_here = partial(composed_logging, setup, begun)
    return Started(
        resolved_config(begun.task_cfg),
        lambda: begun.task_cfg,
        Path(config.hydra.runtime.output_dir),
        job_name(config.hydra.job.override_dirname),
        log_here,
        partial(end_job, setup, begun, log_here),
    )


def composed_logging(setup: Launch, begun: Begun) -> None:
    """Point the logging at a composed job's run.log, its Hydra config current meanwhile."""
    previous = HydraConfig.instance().cfg
    HydraConfig.instance().cfg = begun.ret.hydra_cfg  # type: ignore[assignment]  # begin_job's
    try:
        configure_log(begun.config.hydra.job_logging, setup.config.hydra.verbose)
    finally:
        HydraConfig.instance().cfg = previous


def job_name(override_dirname: str) -> str:
    """How a job's lines name it: its overrides."""
    return override_dirname or "defaults"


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
    from troop.app.configs import task_config

    task_cfg = task_config(config)
    overrides = OmegaConf.to_container(config.hydra.overrides.task)
    ret = started_return(overrides, task_cfg, hydra_cfg)
    Path(output_dir).mkdir(parents=True, exist_ok=True)
    configure_log(config.hydra.job_logging, config.hydra.verbose)
    if config.hydra.output_subdir is not None:
        hydra_output = Path(config.hydra.runtime.output_dir) / Path(config.hydra.output_subdir)
        save_yaml(task_cfg, "config.yaml", hydra_output)
        save_yaml(hydra_cfg, "hydra.yaml", hydra_output)
        save_yaml(config.hydra.overrides.task, "overrides.yaml", hydra_output)
    setup.context.callbacks.on_job_start(config=config, task_function=setup.task_function)
    HydraConfig.instance().cfg = previous
    return Begun(config, task_cfg, ret)


def started_return(overrides: Any, cfg: DictConfig | None, hydra_cfg: Any) -> JobReturn:
    """run_job's JobReturn of a job that starts (its task overrides, configs and directory)."""
    ret = JobReturn()
    ret.cfg = cfg
    ret.hydra_cfg = hydra_cfg
    ret.overrides = overrides
    ret.working_dir = os.getcwd()
    return ret


def save_yaml(cfg: Any, filename: str, folder: Path) -> None:
    """Hydra's _save_config: `cfg` as OmegaConf.to_yaml writes it, into `folder`/`filename`."""
    dump_yaml(OmegaConf.to_container(cfg, enum_to_str=True), filename, folder)


def dump_yaml(container: Any, filename: str, folder: Path) -> None:
    """`container` (a config's plain containers) as OmegaConf.to_yaml writes its config."""
    write_text(yaml_text(container), filename, folder)


def write_text(text: str, filename: str, folder: Path) -> None:
    """A .hydra/ file as Hydra's _save_config writes it (folder made if missing)."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / filename, "w", encoding="utf-8") as file:
        file.write(text)


def end_job(setup: Launch, begun: Begun, log_here: Callable[[], None], outcome: str) -> JobReturn:
    """Hydra's run_job from the task's end: `ended`, then on_job_end (the sweep's logging
    comes back after the batch: `run_group`)."""
    config, ret = begun.config, begun.ret
    name = job_name(config.hydra.job.override_dirname)
    ended(ret, log_here, Path(config.hydra.runtime.output_dir), name, outcome)
    previous = HydraConfig.instance().cfg
    HydraConfig.instance().cfg = ret.hydra_cfg  # type: ignore[assignment]  # begin_job's
    setup.context.callbacks.on_job_end(config=config, job_return=ret)
    HydraConfig.instance().cfg = previous
    return ret


def ended(
    ret: JobReturn,
    log_here: Callable[[], None],
    out_dir: Path,
    name: str,
    outcome: str,
) -> JobReturn:
    """A job's end as run_job's: its outcome in its run.log (`log_here` points the logging
    there) and a progress line on a terminal, as `troop.app.jobs` writes them -> its JobReturn,
    completed."""
    from troop.app.jobs import report

    log_here()
    report(out_dir, name, outcome)
    ret.return_value = None
    ret.status = JobStatus.COMPLETED
    ret.task_name = JobRuntime.instance().get("name")
    _flush_loggers()
    return ret
