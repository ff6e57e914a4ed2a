"""From Hydra's composed config to a checked, typed `Config`; the shipped configs' location.

The schema (`troop.config.schema`) is registered in Hydra's ConfigStore: `troop_schema` types the
primary config, and each planner's schema is a root-level node (`<name>_planner_schema`, not an
option of the `planner` group) that the group's options extend
(`defaults: [/contour_planner_schema@_here_]`), so an option's keys are typed by its planner.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import json
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_module
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, ListConfig, OmegaConf

from troop.config.rules import validate
from troop.config.schema import Config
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
    config = OmegaConf.to_object(cfg)
    assert isinstance(config, Config)
    validate(config)
    return config


def resolved_config(cfg: DictConfig) -> dict[str, Any]:
    """The composed config as plain JSON-able values (enums as their names): what is logged."""
    resolved = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    assert isinstance(resolved, dict)
    return {str(key): value for key, value in resolved.items()}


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
