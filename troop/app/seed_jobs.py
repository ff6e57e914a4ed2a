"""The jobs of a seed group started from one template instead of one composed config each.

A seed group's jobs differ only in what Hydra sets per job: the seed, hydra.overrides.task,
hydra.job.override_dirname, id and num, and hydra.runtime.output_dir. The template holds the
group's composed config once, as plain containers: a job's .hydra/ files and resolved config
are those containers with its keys patched, its folder and log file are resolved from one
scratch copy of the config with its keys set in place. Nothing is copied per job (composing
each job, `troop.app.batched.start_composed`, spends about 30 ms a job copying configs).

Used when that is exact: the task's config holds no interpolation (a seed could change what
it resolves to), every seed is an int, the jobs neither change directory nor set their
environment, and no callback watches jobs (on_job_start and on_job_end would need a composed
config). A job's JobReturn then holds its overrides, status, task name and directory; its cfg
and hydra_cfg stay None (Hydra's sweepers read only its return value).
"""

from __future__ import annotations

import copy
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, cast

from hydra.core.hydra_config import HydraConfig
from hydra.core.utils import JobReturn, configure_log
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from troop.app.batched import (
    SEED,
    JobKeys,
    Launch,
    SeedGroups,
    Started,
    dump_yaml,
    ended,
    group_key,
    job_keys,
    job_name,
    side_by_side,
    started_return,
)
from troop.app.configs import resolved_config, task_config

OUTPUT_DIR = "hydra.runtime.output_dir"  # set once a job's folder is resolved


@dataclass(frozen=True)
class SeedTemplate:
    """A seed group's composed config, shared by its jobs."""

    base: DictConfig  # the group's composed config (not to be changed)
    scratch: DictConfig  # a copy, a job's keys set in place to resolve its folder and logging
    task: dict[str, Any]  # the task's config as .hydra/config.yaml holds it
    hydra: dict[str, Any]  # {"hydra": Hydra's section} as .hydra/hydra.yaml holds it
    resolved: dict[str, Any]  # the task's config resolved (`resolved_config`)
    logging: JobLogging  # the jobs' logging, configured from each job's resolved values


def seed_template(
    setup: Launch,
    loader: SeedGroups,
    overrides: Sequence[Sequence[str]],
    numbers: Sequence[int],
) -> tuple[SeedTemplate, list[JobKeys]] | None:
    """The template of a batch of one seed group's jobs (their overrides and job numbers) and
    each job's keys, or None when the template would not be exact."""
    if len(overrides) < 2 or group_key(overrides[0]) is None or watched(setup.context.callbacks):
        return None
    base = loader.base(setup.config, overrides[0])
    keys = [job_keys(base, o, n) for o, n in zip(overrides, numbers, strict=True)]
    if not side_by_side(base) or any(type(k.seed) is not int for k in keys):
        return None
    task_cfg = task_config(base)
    task = cast(dict[str, Any], OmegaConf.to_container(task_cfg, enum_to_str=True))
    if interpolated(task):
        return None
    scratch = copy.deepcopy(base)
    OmegaConf.set_readonly(scratch, False)
    OmegaConf.set_struct(scratch, False)
    hydra: dict[str, Any] = {"hydra": OmegaConf.to_container(base.hydra, enum_to_str=True)}
    logging = JobLogging()
    return SeedTemplate(base, scratch, task, hydra, resolved_config(task_cfg), logging), keys


class JobLogging:
    """One config node for the job logging of a group's jobs, set to a job's resolved values
    before Hydra's configure_log reads it (a node made per job costs more than the logging)."""

    def __init__(self) -> None:
        self.node: DictConfig | None = None

    def configure(self, values: dict[str, Any] | None, verbose: Any) -> None:
        """Hydra's configure_log of a job's resolved `hydra.job_logging` (None: Hydra's default)."""
        if values is not None and (self.node is None or not assigned(self.node, values)):
            self.node = OmegaConf.create(values)
        configure_log(None if values is None else self.node, verbose)  # type: ignore[arg-type]


def assigned(node: DictConfig, values: dict[str, Any]) -> bool:
    """Set `node`'s values to `values`' where they differ -> False when their keys differ
    anywhere (the node may then be partly set: make a new one)."""
    if set(node.keys()) != set(values) or not all(
        isinstance(node[key], DictConfig) == isinstance(value, dict)
        for key, value in values.items()
    ):
        return False
    inner = [(node[key], value) for key, value in values.items() if isinstance(value, dict)]
    if not all(assigned(child, value) for child, value in inner):
        return False
    for key, value in values.items():
        if not isinstance(value, dict) and node[key] != value:
            node[key] = value
    return True


def watched(callbacks: Any) -> bool:
    """Whether a callback of the sweep implements on_job_start or on_job_end."""
    return any(
        type(c).on_job_start is not Callback.on_job_start
        or type(c).on_job_end is not Callback.on_job_end
        for c in getattr(callbacks, "callbacks", [])
    )


def interpolated(node: Any) -> bool:
    """Whether a plain container holds an interpolation (`${...}`) anywhere."""
    if isinstance(node, dict):
        return any(interpolated(value) for value in node.values())
    if isinstance(node, list):
        return any(interpolated(value) for value in node)
    return isinstance(node, str) and "${" in node


def start_seed_job(setup: Launch, template: SeedTemplate, keys: JobKeys) -> Started:
    """Hydra's run_job up to the task for the job of `keys`: its folder, its logging (run.log)
    and .hydra/, from the template."""
    out_dir, logging = resolve_job(template.scratch, keys)
    out_dir.mkdir(parents=True, exist_ok=True)
    template.logging.configure(logging, setup.config.hydra.verbose)
    subdir = template.base.hydra.output_subdir
    if subdir is not None:
        folder = out_dir / str(subdir)
        dump_yaml({**template.task, SEED: keys.seed}, "config.yaml", folder)
        hydra = patched(template.hydra, {**keys.hydra(), OUTPUT_DIR: str(out_dir)})
        dump_yaml(hydra, "hydra.yaml", folder)
        dump_yaml(keys.task, "overrides.yaml", folder)
    ret = started_return(keys.task, None, None)
    name = job_name(keys.override_dirname)
    return Started(
        {**template.resolved, SEED: keys.seed},
        partial(composed_task, template.base, keys.seed),
        out_dir,
        name,
        partial(
            end_seed_job, setup, ret, partial(template.logging.configure, logging), out_dir, name
        ),
    )


def resolve_job(scratch: DictConfig, keys: JobKeys) -> tuple[Path, dict[str, Any] | None]:
    """The job's folder (absolute) and its resolved job logging, from `scratch` with the
    job's keys set (and HydraConfig on it, for `${hydra:...}` in either)."""
    scratch[SEED] = keys.seed
    for key, value in keys.hydra().items():
        OmegaConf.update(scratch, key, value, merge=False)
    hydra = scratch.hydra
    instance = HydraConfig.instance()
    previous, instance.cfg = instance.cfg, scratch  # type: ignore[assignment]  # as set_config's
    try:
        folder = os.path.join(str(hydra.sweep.dir), str(hydra.sweep.subdir))
        hydra.runtime.output_dir = out_dir = os.path.abspath(folder)
        logging = hydra.job_logging
        if logging is not None:
            logging = cast(dict[str, Any], OmegaConf.to_container(logging, resolve=True))
    finally:
        instance.cfg = previous
    return Path(out_dir), logging


def patched(container: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """`container` with a value set at each dotted path of `changes`; the dicts along those
    paths copied, the rest shared."""
    out = dict(container)
    for path, value in changes.items():
        *parents, last = path.split(".")
        node = out
        for key in parents:
            node[key] = node = dict(node[key])
        node[last] = value
    return out


def composed_task(base: DictConfig, seed: int) -> DictConfig:
    """The job's composed config without Hydra's section: the group's with its seed."""
    cfg = task_config(base)
    OmegaConf.update(cfg, SEED, seed, merge=True)
    return cfg


def end_seed_job(
    setup: Launch,
    ret: JobReturn,
    logging: Callable[[Any], None],
    out_dir: Path,
    name: str,
    outcome: str,
) -> JobReturn:
    """Hydra's run_job from the task's end (`ended`), for a job started from the template."""
    ended(setup, ret, logging, out_dir, name, outcome)
    configure_log(setup.config.hydra.hydra_logging, setup.config.hydra.verbose)
    return ret
