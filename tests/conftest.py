"""Shared fixtures: composing the shipped Hydra configs into typed `Config` objects."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

import troop.run  # noqa: F401  (registers the `troop_schema` node in Hydra's ConfigStore)
from troop.config import Config


@pytest.fixture
def compose_config() -> Iterator[Callable[..., Config]]:
    """compose_config(*overrides) -> the typed Config that `python -m troop.run` would see."""
    GlobalHydra.instance().clear()

    def _compose(*overrides: str) -> Config:
        GlobalHydra.instance().clear()
        with initialize_config_module(version_base="1.3", config_module="troop.conf"):
            cfg = compose("config", overrides=list(overrides))
        config = OmegaConf.to_object(cfg)
        assert isinstance(config, Config)
        return config

    yield _compose
    GlobalHydra.instance().clear()
