"""The recorders a run's `record` config asks for, the files they claim, and the run's header."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from troop.config.schema import Config, CostsConfig, CostSelection, RecordConfig, Viewer
from troop.core.escape import escape_metadata
from troop.core.planners.base import Planner
from troop.core.scenario import Scenario
from troop.core.world import Obstacles, map_grid, map_height
from troop.errors import UserError
from troop.log_contract import LOG_FILE, RECORDING_FILE
from troop.record.mcap.recorder import McapRecorder
from troop.record.recorder import ObstacleMap, Recorder, RunHeader


def cost_vehicles(selection: CostsConfig, n_vehicles: int) -> np.ndarray:
    """Indices of the vehicles whose cost vectors are recorded, ascending."""
    if selection.vehicles is CostSelection.all:
        return np.arange(n_vehicles)
    if selection.vehicles is CostSelection.first:
        return np.arange(min(selection.first, n_vehicles))
    return np.unique(np.asarray(selection.listed, dtype=np.intp))


def make_header(
    config: Config, scenario: Scenario, planner: Planner, resolved: dict[str, Any], rid: str
) -> RunHeader:
    """The run's static header, built once for every recorder (the map M_p sampled once)."""
    workspace = scenario.world.workspace
    points, size = map_grid(workspace, config.record.map_cells)

    def field_of(obstacles: Obstacles) -> np.ndarray:
        return planner.obstacle_field(points, obstacles).astype(np.float32)

    return RunHeader(
        scenario=scenario,
        contour=planner.contour,
        planner_metadata=planner.log_metadata() | escape_metadata(config.planner.escape),
        obstacle_map=ObstacleMap(
            field_of(scenario.world.obstacles), workspace.lower[:2], size, map_height(workspace)
        ),
        config=resolved,
        cost_vehicles=cost_vehicles(config.record.costs, scenario.n_vehicles),
        recording_id=rid,
        sensing=config.sensing,
        field_of=field_of,
    )


def wanted_files(record: RecordConfig) -> list[str]:
    return [
        name for name, wanted in ((RECORDING_FILE, record.rrd), (LOG_FILE, record.mcap)) if wanted
    ]


@contextmanager
def claimed_outputs(out_dir: Path, names: list[str]) -> Iterator[None]:
    """Claim every output file first (exclusive create): a second run started into the same
    folder stops here, before it can touch the first one's files. If the block raises, files
    that were claimed but never written are removed again."""
    claimed: list[Path] = []
    try:
        for name in names:
            (out_dir / name).open("xb").close()
            claimed.append(out_dir / name)
    except FileExistsError as error:
        for path in claimed:
            path.unlink()
        message = f"{error.filename} exists already; a run folder is never overwritten"
        raise UserError(message) from None
    try:
        yield
    except BaseException:
        for path in claimed:
            if path.exists() and path.stat().st_size == 0:
                path.unlink()  # claimed but never written
        raise


def rerun_recorder(record: RecordConfig, out_dir: Path) -> list[Recorder]:
    """The Rerun recorder, if `record` asks for a file or a live viewer (rerun loads only then)."""
    if not record.rrd and record.viewer is Viewer.none:
        return []
    from troop.record.rerun.recorder import RerunRecorder

    return [RerunRecorder(record, out_dir / RECORDING_FILE if record.rrd else None)]


def mcap_recorder(record: RecordConfig, out_dir: Path) -> Recorder | None:
    return McapRecorder(out_dir / LOG_FILE) if record.mcap else None
