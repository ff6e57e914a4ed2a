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
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, cast

from hydra.core.hydra_config import HydraConfig
from hydra.core.utils import configure_log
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
    write_text,
)
from troop.app.configs import resolved_config, task_config
from troop.app.yaml_text import TemplateText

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
    config_text: TemplateText  # config.yaml's text, the seed apart
    hydra_text: TemplateText  # hydra.yaml's, the job's keys and folder apart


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
    texts = TemplateText(task, [SEED]), TemplateText(hydra, [*keys[0].hydra(), OUTPUT_DIR])
    resolved = resolved_config(task_cfg)
    return SeedTemplate(base, scratch, task, hydra, resolved, JobLogging(), *texts), keys


class JobLogging:
    """The job logging of a group's jobs: Hydra's configure_log of a job's resolved
    `hydra.job_logging` values, from one config node set to them (a node made per job costs more
    than the logging). When what it configured last is still in place and the job's values
    differ from those only in the file names of FileHandlers on the root logger, those handlers
    are moved to the job's files instead (what a new configure_log would leave but cheaper). A
    job's file opened again (at its run's end, after other jobs started) is appended to, whatever
    the handler's mode: its lines so far stay, as in the one opening of Hydra's run_job."""

    def __init__(self) -> None:
        self.node: DictConfig | None = None
        self.installed: Installed | None = None  # what it configured last
        self.opened: set[str] = set()  # the files its FileHandlers opened (absolute)

    def configure(self, values: dict[str, Any] | None, verbose: Any) -> None:
        """Point the logging at the job of these resolved values (None: Hydra's default)."""
        if values is not None and self.moved(values, verbose):
            return
        given = None if values is None else appending(values, self.opened)
        if given is not None and (self.node is None or not assigned(self.node, given)):
            self.node = OmegaConf.create(given)
        self.installed = None
        configure_log(None if given is None else self.node, verbose)  # type: ignore[arg-type]
        if values is not None:
            self.installed = Installed(values, verbose, *root_state())
            self.opened |= {path for _, path in file_handlers(values)}

    def moved(self, values: dict[str, Any], verbose: Any) -> bool:
        """Move the file handlers to the job's files if only their names differ -> whether so."""
        now = self.installed
        if now is None or now.verbose != verbose or not now.in_place():
            return False
        files = file_moves(now.values, values)
        handlers = {handler.name: handler for handler in logging.getLogger().handlers}
        if files is None or any(type(handlers.get(n)) is not logging.FileHandler for n in files):
            return False
        for name, filename in files.items():
            path = os.path.abspath(os.fspath(filename))
            mode = "a" if path in self.opened else values["handlers"][name].get("mode", "a")
            move_file_handler(cast(logging.FileHandler, handlers[name]), path, mode)
            self.opened.add(path)
        self.installed = Installed(values, verbose, *root_state())
        return True


@dataclass(frozen=True)
class Installed:
    """A job logging configure_log set up, and the root logger as it left it."""

    values: dict[str, Any]
    verbose: Any
    handlers: tuple[logging.Handler, ...]
    level: int

    def in_place(self) -> bool:
        """Whether the root logger still has those handlers (the same objects) and level."""
        handlers, level = root_state()
        same = len(handlers) == len(self.handlers) and all(
            a is b for a, b in zip(handlers, self.handlers, strict=True)
        )
        return same and level == self.level


def root_state() -> tuple[tuple[logging.Handler, ...], int]:
    root = logging.getLogger()
    return tuple(root.handlers), root.level


def file_moves(old: dict[str, Any], new: dict[str, Any]) -> dict[str, Any] | None:
    """{handler name: new file name} when two logging configs (dictConfig's schema, existing
    loggers kept) differ only in the `filename` of FileHandlers, else None."""
    if new.get("disable_existing_loggers") is not False or new.get("incremental"):
        return None  # configuring anew would change loggers made since
    rest = [key for key in {*old, *new} if key != "handlers"]
    old_handlers, new_handlers = old.get("handlers"), new.get("handlers")
    if any(old.get(k) != new.get(k) for k in rest) or not isinstance(new_handlers, dict):
        return None
    if not isinstance(old_handlers, dict) or old_handlers.keys() != new_handlers.keys():
        return None
    files = {}
    for name, handler in new_handlers.items():
        before = old_handlers[name]
        if handler == before:
            continue
        if (
            not isinstance(handler, dict)
            or not isinstance(before, dict)
            or "filename" not in handler
        ):
            return None
        if handler.get("class") != "logging.FileHandler" or unnamed(handler) != unnamed(before):
            return None
        files[name] = handler["filename"]
    return files


def unnamed(handler: dict[str, Any]) -> dict[str, Any]:
    """A handler's config but its file name."""
    return {key: value for key, value in handler.items() if key != "filename"}


def file_handlers(values: dict[str, Any]) -> list[tuple[str, str]]:
    """(name, absolute file name) of the FileHandlers of a logging config."""
    handlers = values.get("handlers")
    return [
        (name, os.path.abspath(os.fspath(handler["filename"])))
        for name, handler in (handlers.items() if isinstance(handlers, dict) else [])
        if isinstance(handler, dict)
        and handler.get("class") == "logging.FileHandler"
        and "filename" in handler
    ]


def appending(values: dict[str, Any], opened: set[str]) -> dict[str, Any]:
    """A logging config with mode "a" for its FileHandlers of files in `opened`."""
    again = [name for name, path in file_handlers(values) if path in opened]
    if not again:
        return values
    handlers = {**values["handlers"]}
    for name in again:
        handlers[name] = {**handlers[name], "mode": "a"}
    return {**values, "handlers": handlers}


def move_file_handler(handler: logging.FileHandler, path: str, mode: str) -> None:
    """Close the handler's file and open `path` (absolute) in its place in `mode`, as a new
    FileHandler of that mode and the handler's encoding and delay would."""
    if path == handler.baseFilename:
        return
    handler.acquire()
    try:
        handler.flush()
        old, handler.baseFilename, handler.mode = handler.stream, path, mode
        handler.stream = None if handler.delay else handler._open()
    finally:
        handler.release()
    if old is not None:
        old.close()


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
    out_dir, values = resolve_job(template.scratch, keys)
    out_dir.mkdir(parents=True, exist_ok=True)
    log_here = partial(template.logging.configure, values, setup.config.hydra.verbose)
    log_here()
    subdir = template.base.hydra.output_subdir
    if subdir is not None:
        folder = out_dir / str(subdir)
        config = {**template.task, SEED: keys.seed}
        write_text(template.config_text.text(config), "config.yaml", folder)
        hydra = patched(template.hydra, {**keys.hydra(), OUTPUT_DIR: str(out_dir)})
        write_text(template.hydra_text.text(hydra), "hydra.yaml", folder)
        dump_yaml(keys.task, "overrides.yaml", folder)
    ret = started_return(keys.task, None, None)
    name = job_name(keys.override_dirname)
    return Started(
        {**template.resolved, SEED: keys.seed},
        partial(composed_task, template.base, keys.seed),
        out_dir,
        name,
        log_here,
        partial(ended, ret, log_here, out_dir, name),  # the sweep's logging: after the batch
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
        values = hydra.job_logging
        if values is not None:
            values = cast(dict[str, Any], OmegaConf.to_container(values, resolve=True))
    finally:
        instance.cfg = previous
    return Path(out_dir), values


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
