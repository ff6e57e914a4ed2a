"""The `tune` keys of `python -m troop.tune` (conf/tune.yaml): what every Optuna trial runs.

`TuningConfig` is the run's `Config` plus `tune`: a trial's config is exactly what
`python -m troop.run` would compose from the same overrides, with the tuning keys beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from troop.config.rules import SEED_LIMIT, at_least, at_most, counted, each, rules, safe_name
from troop.config.schema import Config
from troop.errors import ConfigError


@dataclass
class TuningSeeds:
    first: int = field(metadata=rules(at_least(0), at_most(SEED_LIMIT)))  # seeds first ..
    count: int = field(metadata=rules(at_least(1), counted))  # .. first + count - 1

    def check(self, key: str) -> None:
        if self.first + self.count - 1 > SEED_LIMIT:
            raise ConfigError(f"{key}.count", f"first + count - 1 <= {SEED_LIMIT}", self.count)


@dataclass
class TuneConfig:
    seeds: TuningSeeds  # every trial runs these seeds on every scenario
    scenarios: list[str] = field(metadata=rules(each(safe_name)))  # options of the scenario
    # group; the objective weighs each equally

    def check(self, key: str) -> None:
        if not self.scenarios:
            raise ConfigError(f"{key}.scenarios", "at least one scenario", [])


@dataclass
class TuningConfig(Config):
    # Untyped here: merged after the planner option, PlannerConfig would replace the option's
    # own schema (ContourPlannerConfig, ...); the option's schema still types every key.
    planner: Any
    tune: TuneConfig  # the trials' seeds and scenarios
