"""Shared fixtures: composing the shipped Hydra configs into typed `Config` objects."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from troop.app.configs import compose_config as compose
from troop.config.schema import Config


@pytest.fixture
def compose_config() -> Callable[..., Config]:
    """compose_config(*overrides) -> the typed Config that `python -m troop.run` would see."""
    return compose
