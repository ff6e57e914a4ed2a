"""Planners: one module per implementation of the interface in `base`, chosen by the schema of
the `planner` config group's option (`make_planner`)."""

from __future__ import annotations

from troop.config.schema import ContourPlannerConfig, PlannerConfig
from troop.core.planners.base import Planner
from troop.core.planners.contour import ContourPlanner

IMPLEMENTATIONS: dict[type[PlannerConfig], type] = {
    ContourPlannerConfig: ContourPlanner,  # planner=paper, planner=passino
}


def make_planner(config: PlannerConfig) -> Planner:
    """The planner that `config`'s schema names."""
    try:
        implementation = IMPLEMENTATIONS[type(config)]
    except KeyError:
        raise TypeError(f"no planner implements {type(config).__name__}") from None
    planner: Planner = implementation(config)
    return planner
