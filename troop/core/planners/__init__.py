"""Planners: one module per implementation of the interface in `base`.

`PLANNERS` names each planner's config schema and how to build it: the app registers every schema
with Hydra (as `<name>_planner_schema`, which the `planner` group's options extend) and
`make_planner` builds, for one run of a scenario, the planner that a composed config's schema
names (its safe-distance rule repeated and kept out of cores as the scenario's `safe_passes`
and `core_guard` say). A planner that
needs the run's facts (the vehicles' steps lambda_i, the sample time) is built from the config
and the scenario; one built from its config alone is wrapped in `from_config`, one that needs
only the scenario's dimension D (2 or 3: the sampling planners) in `in_space`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from troop.config.schema import (
    ContourPlannerConfig,
    KhatibPlannerConfig,
    LiteralPlannerConfig,
    OrcaPlannerConfig,
    PlannerConfig,
    SampledPlannerConfig,
)
from troop.core.planners.base import DECISION_KINDS, Planner
from troop.core.planners.contour import ContourPlanner
from troop.core.planners.crowding import for_crowds
from troop.core.planners.khatib import KhatibPlanner
from troop.core.planners.literal import LiteralPlanner
from troop.core.planners.orca import OrcaPlanner

if TYPE_CHECKING:  # troop.core.scenario imports this package (its Contour)
    from troop.core.scenario import Scenario

Factory = Callable[[Any, "Scenario"], Planner]  # (its config, the run's scenario) -> planner


def from_config(implementation: Callable[[Any], Planner]) -> Factory:
    """The factory of a planner built from its config alone (the scenario unused)."""
    return lambda config, _scenario: implementation(config)


def in_space(implementation: Callable[[Any, int], Planner]) -> Factory:
    """The factory of a planner built from its config and the scenario's dimension D."""
    return lambda config, scenario: implementation(config, scenario.dims)


PLANNERS: dict[str, tuple[type[PlannerConfig], Factory]] = {
    "contour": (ContourPlannerConfig, in_space(ContourPlanner)),  # planner=paper, =passino
    "literal": (LiteralPlannerConfig, in_space(LiteralPlanner)),  # planner=paper_literal
    "khatib": (KhatibPlannerConfig, from_config(KhatibPlanner)),  # planner=khatib
    "orca": (OrcaPlannerConfig, OrcaPlanner),  # planner=orca
}


ENTRY_KINDS = {KhatibPlannerConfig: "potential", OrcaPlannerConfig: "velocity"}  # no contour


def decision_width(config: PlannerConfig) -> int:
    """L, the entries of each logged term vector: N for a sampling planner, else its kind's."""
    if isinstance(config, SampledPlannerConfig):
        return config.n_directions
    return len(DECISION_KINDS[ENTRY_KINDS[type(config)]])


def make_planner(config: PlannerConfig, scenario: Scenario) -> Planner:
    """The planner that `config`'s schema names, for one run of `scenario`."""
    for schema, factory in PLANNERS.values():
        if type(config) is schema:
            return for_crowds(factory(config, scenario), scenario)
    raise TypeError(f"no planner implements {type(config).__name__}")
