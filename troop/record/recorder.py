"""The small interface between a run and whatever records it: `start(header)` once,
`record(step)` for every pose k = 0..K in order, `close(outcome)` exactly once.

The app builds the run's static `RunHeader` (world, map, troop, config) once and hands the same
header to every recorder; `troop.app.lifecycle` closes every recorder whatever the others do.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from troop.config.schema import SensingConfig
from troop.core.planners.base import Contour
from troop.core.scenario import Scenario
from troop.core.state import StepRecord
from troop.core.world import Obstacles


@dataclass(frozen=True)
class ObstacleMap:
    """M_p sampled on a grid over the workspace (eq. 12), computed once per run; in 3-D a
    horizontal slice at `height` (`troop.core.world.map_height`)."""

    values: np.ndarray  # (rows, cols) float32, row 0 at the lowest y, column 0 the lowest x
    lower: np.ndarray  # (2,) the workspace's lowest corner in x and y: the grid's origin
    cell_size: np.ndarray  # (2,) width and height of a cell
    height: float | None = None  # z of the slice in 3-D (None in the plane)


@dataclass(frozen=True)
class RunHeader:
    """Everything static about a run, for every recorder."""

    scenario: Scenario  # the world and the troop
    contour: Contour | None  # the directions the logged cost vectors are indexed by (None:
    # a planner without a contour, whose troop.world `decision` names the entries)
    planner_metadata: dict[str, Any]  # the planner's parameters for troop.world (log_metadata)
    obstacle_map: ObstacleMap
    config: dict[str, Any]  # the resolved config (without Hydra's section), as logged
    cost_vehicles: np.ndarray  # (c,) ascending: the vehicles whose cost vectors are recorded
    recording_id: str  # names the run in a viewer: same config and seed, same id
    sensing: SensingConfig  # what the troop knows of the world (`full`: everything, exactly)
    field_of: Callable[[Obstacles], np.ndarray]  # M_p of any obstacles on obstacle_map's grid:
    # (rows, cols) float32, the planner's obstacle_field (a map of what the troop knows)


@dataclass(frozen=True)
class RunOutcome:
    complete: bool  # False when the run was cut short by an error or a signal
    steps: int  # K, the number of steps taken
    reason: str  # "all arrived", "max_steps", or the exception's name


class Recorder(Protocol):
    def start(self, header: RunHeader) -> None:
        """Open the output and write the static content; the output exists once this returns."""

    def record(self, step: StepRecord) -> None:
        """Take pose k (and its costs); called for k = 0..K in order."""

    def close(self, outcome: RunOutcome) -> None:
        """Finish the output, valid and marked complete or incomplete; called once after start."""
