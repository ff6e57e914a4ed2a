"""Core fixtures: hand-made scenario configs, varied from the shipped defaults."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import pytest

from troop.config.rules import validate
from troop.config.schema import BoxConfig, Config, ScenarioConfig


@pytest.fixture
def arrival_scenario(compose_config: Callable[..., Config]) -> Callable[..., ScenarioConfig]:
    """arrival_scenario(**overrides) -> a checked ScenarioConfig: the base scenario's values
    (the `scenario` section of conf/config.yaml) with two vehicles and no obstacles, unless
    overridden.

    Vehicle 0 goes straight up from (0,0) to (0, 3.05), 0.1 per step: within 1.0 after 21 steps.
    Vehicle 1 is far away, 1.55 from its goal: within 1.0 after 6 steps.
    """
    base = compose_config().scenario
    no_obstacles = replace(base.obstacles, count=0, region=None)

    def make(**overrides: Any) -> ScenarioConfig:
        values: dict[str, Any] = {
            "name": "arrival",
            "workspace": BoxConfig(lower=[-10.0, -10.0], upper=[10.0, 10.0]),
            "starts": [[0.0, 0.0], [8.0, -8.0]],
            "goals": [[0.0, 3.05], [8.0, -6.45]],
            "vehicle_goal": [0, 1],
            "step_range": [0.1, 0.1],
            "goal_tolerance": 1.0,
            "max_steps": 100,
            "obstacles": no_obstacles,
        }
        values.update(overrides)
        config = replace(base, **values)
        validate(config, "scenario")
        return config

    return make
