"""From Hydra's composed config to a checked, typed `Config`; the shipped configs' location.

The schema (`troop.config.schema`) is registered in Hydra's ConfigStore: `troop_schema` types the
primary config, and each planner's schema is a root-level node (`<name>_planner_schema`, not an
option of the `planner` group) that the group's options extend
(`defaults: [/contour_planner_schema@_here_]`), so an option's keys are typed by its planner.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import importlib.util
import json
import os
import re
import sys
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_module
from hydra._internal.utils import get_args_parser
from hydra.core.config_search_path import ConfigSearchPath
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.core.plugins import Plugins
from hydra.plugins.search_path_plugin import SearchPathPlugin
from omegaconf import DictConfig, ListConfig, OmegaConf, open_dict, read_write
from omegaconf.errors import OmegaConfBaseException

from troop.config.rules import validate
from troop.config.schema import Config, without_options_off
from troop.core.planners import PLANNERS
from troop.errors import UserError

ConfigStore.instance().store(name="troop_schema", node=Config)
for name, (schema, _) in PLANNERS.items():
    ConfigStore.instance().store(name=f"{name}_planner_schema", node=schema)


def config_path() -> str:
    """The shipped configs: the installed package's, else the checkout's `conf/`."""
    if importlib.util.find_spec("troop.conf") is not None:
        return "pkg://troop.conf"
    return str(Path(__file__).resolve().parents[2] / "conf")


class UserConfigsFirst(SearchPathPlugin):
    """`--config-dir DIR` before the shipped configs: `DIR/scenario/two_groups.yaml` replaces
    the shipped `two_groups`. (Hydra itself puts DIR after them, so a file with a shipped name
    would be ignored.) Hydra still adds DIR after them too, and checks that it exists."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        args, _ = get_args_parser().parse_known_args(sys.argv[1:])
        if args.config_dir is None or not os.path.isdir(args.config_dir):
            return  # Hydra reports a missing folder
        folder = f"file://{os.path.abspath(args.config_dir)}"
        search_path.prepend(provider="troop --config-dir", path=folder, anchor="main")


def user_configs_first() -> None:
    """Let the command's `--config-dir` take precedence over the shipped configs (the CLI only:
    it reads sys.argv)."""
    Plugins.instance().register(UserConfigsFirst)


def check_known_keys(node: Any, key: str = "") -> None:
    """Refuse keys the schema does not declare: `+planner.foo=1` would be ignored silently."""
    if isinstance(node, DictConfig):
        schema = declared_keys(node)
        for name in node:
            path = f"{key}.{name!s}" if key else str(name)
            if schema is not None and name not in schema[1]:
                raise UserError(
                    f"{path}: unknown key ({schema[0]} has no {name!r}); "
                    "a '+' or '++' override adds a key that troop never reads"
                )
            check_known_keys(node[name], path)  # None for an unset optional section
    elif isinstance(node, ListConfig):
        for i, item in enumerate(node):
            check_known_keys(item, f"{key}[{i}]")


def declared_keys(node: DictConfig) -> tuple[str, set[str]] | None:
    """The name and the keys of `node`'s dataclass schema; None for an untyped node."""
    schema = OmegaConf.get_type(node)
    if schema is None or not dataclasses.is_dataclass(schema):
        return None
    return schema.__name__, {f.name for f in dataclasses.fields(schema)}


def load_config(cfg: DictConfig) -> Config:
    """The composed `cfg` (without Hydra's section) as a checked Config. Raises UserError."""
    missing = sorted(OmegaConf.missing_keys(cfg))
    if missing:
        raise UserError(f"{missing[0]}: no value given (every key needs one; see conf/)")
    check_known_keys(cfg)
    try:
        config = OmegaConf.to_object(cfg)
    except OmegaConfBaseException as error:  # a key deleted by a `~` override, say
        raise UserError(unbuilt(error)) from None
    assert isinstance(config, Config)
    validate(config)
    return config


def unbuilt(error: OmegaConfBaseException) -> str:
    """Why OmegaConf could not build the schema's dataclasses, naming the key."""
    node = getattr(error, "full_key", None) or ""
    missing = re.search(r"missing \d+ required positional arguments?: (.*)", str(error))
    if missing:
        name = re.findall(r"'(\w+)'", missing[1])[0]
        key = f"{node}.{name}" if node else name
        return f"{key}: no value given (every key needs one; a '~' override deletes it)"
    reason = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
    return f"{node or 'config'}: {reason}"


def resolved_config(cfg: DictConfig) -> dict[str, Any]:
    """The composed config as plain JSON-able values (enums as their names): what is logged
    and digested (options that are off left out: `without_options_off`)."""
    resolved = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    assert isinstance(resolved, dict)
    return without_options_off({str(key): value for key, value in resolved.items()})


def task_config(config: DictConfig) -> DictConfig:
    """A copy of `config` without Hydra's section, as run_job's, that does not copy that
    section (the copy meets an empty stand-in for it, then drops it)."""
    stand_in = {id(config._get_node("hydra")): DictConfig({})}
    task_cfg = copy.deepcopy(config, stand_in)
    with read_write(task_cfg), open_dict(task_cfg):
        del task_cfg["hydra"]
    return task_cfg


def digest(resolved: dict[str, Any]) -> str:
    """sha256 of a resolved config (without Hydra's section)."""
    return hashlib.sha256(json.dumps(resolved, sort_keys=True).encode()).hexdigest()


def recording_id(scenario: str, seed: int, resolved: dict[str, Any]) -> str:
    """Names a run in the viewer: the same config and seed replace, other configs stay apart."""
    simulated = {k: v for k, v in resolved.items() if k != "record"}
    return f"{scenario}-seed{seed}-{digest(simulated)[:8]}"


def composed(*overrides: str) -> DictConfig:
    """The config `python -m troop.run OVERRIDES...` composes (without Hydra's section), composed
    in-process: for studies, benchmarks and tests (Hydra's global state is cleared around it)."""
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(version_base="1.3", config_module="troop.conf"):
            return compose("config", overrides=list(overrides))
    finally:
        GlobalHydra.instance().clear()


def compose_config(*overrides: str) -> Config:
    """The checked Config that `python -m troop.run OVERRIDES...` would run."""
    return load_config(composed(*overrides))
