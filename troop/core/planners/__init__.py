"""Planners: one module per implementation of the interface in `base`.

`PLANNERS` names each planner's config schema and implementation: the app registers every schema
with Hydra (as `<name>_planner_schema`, which the `planner` group's options extend) and
`make_planner` builds the implementation that a composed config's schema names.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from troop.config.schema import (
    ContourPlannerConfig,
    KhatibPlannerConfig,
    LiteralPlannerConfig,
    PlannerConfig,
)
from troop.core.planners.base import Planner
from troop.core.planners.contour import ContourPlanner
from troop.core.planners.khatib import KhatibPlanner
from troop.core.planners.literal import LiteralPlanner

PLANNERS: dict[str, tuple[type[PlannerConfig], Callable[[Any], Planner]]] = {
    "contour": (ContourPlannerConfig, ContourPlanner),  # planner=paper, planner=passino
    "literal": (LiteralPlannerConfig, LiteralPlanner),  # planner=paper_literal
    "khatib": (KhatibPlannerConfig, KhatibPlanner),  # planner=khatib
}


def make_planner(config: PlannerConfig) -> Planner:
    """The planner that `config`'s schema names."""
    for schema, implementation in PLANNERS.values():
        if type(config) is schema:
            return implementation(config)
    raise TypeError(f"no planner implements {type(config).__name__}")
