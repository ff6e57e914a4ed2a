"""troop.app.recorders: whose cost vectors are recorded, the run's header, the claimed outputs."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from troop.app.recorders import claimed_outputs, cost_vehicles, make_header
from troop.config.schema import Config, CostsConfig, CostSelection
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.world import map_grid, obstacle_map
from troop.errors import UserError


def costs(vehicles: CostSelection, first: int = 8, listed: list[int] | None = None) -> CostsConfig:
    return CostsConfig(vehicles=vehicles, first=first, listed=listed or [])


def test_all_first_and_listed_selections() -> None:
    assert cost_vehicles(costs(CostSelection.all), 5).tolist() == [0, 1, 2, 3, 4]
    assert cost_vehicles(costs(CostSelection.first, first=3), 5).tolist() == [
        0,
        1,
        2,
    ]
    assert cost_vehicles(costs(CostSelection.first, first=8), 5).tolist() == list(range(5))
    listed = costs(CostSelection.listed, listed=[4, 0, 4])
    assert cost_vehicles(listed, 5).tolist() == [0, 4]
    assert cost_vehicles(costs(CostSelection.listed), 5).dtype == np.intp


def test_the_header_holds_the_map_of_the_planners_obstacle_field(
    compose_config: Callable[..., Config],
) -> None:
    config = compose_config("record.map_cells=20", "scenario=passino")
    scenario = build_scenario(config.scenario, 0)
    planner = make_planner(config.planner, scenario)
    header = make_header(config, scenario, planner, {"seed": 0}, "rid")
    points, size = map_grid(scenario.world.workspace, 20)
    expected = obstacle_map(points, scenario.world.obstacles, config.planner.obstacle_combine)
    assert header.obstacle_map.values.shape == (20, 20)
    assert header.obstacle_map.values.dtype == np.float32
    np.testing.assert_array_equal(header.obstacle_map.values, expected.astype(np.float32))
    assert header.obstacle_map.cell_size.tolist() == size.tolist() == [1.5, 1.5]
    assert header.obstacle_map.lower.tolist() == [0.0, 0.0]
    assert header.contour is planner.contour
    assert header.cost_vehicles.tolist() == [0]
    assert (header.scenario, header.config, header.recording_id) == (scenario, {"seed": 0}, "rid")


def test_claimed_outputs_refuse_a_used_folder_and_drop_what_was_never_written(
    tmp_path: Path,
) -> None:
    (tmp_path / "run.mcap").write_bytes(b"the first run's log")
    with (
        pytest.raises(UserError, match="exists already"),
        claimed_outputs(tmp_path, ["run.rrd", "run.mcap"]),
    ):
        pytest.fail("a used folder must not be claimed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]  # run.rrd given back
    assert (tmp_path / "run.mcap").read_bytes() == b"the first run's log"

    fresh = tmp_path / "fresh"
    fresh.mkdir()
    with pytest.raises(RuntimeError), claimed_outputs(fresh, ["run.rrd", "run.mcap"]):
        assert sorted(p.name for p in fresh.iterdir()) == ["run.mcap", "run.rrd"]
        (fresh / "run.mcap").write_bytes(b"half a log")
        raise RuntimeError
    assert sorted(p.name for p in fresh.iterdir()) == ["run.mcap"]  # the empty claim is gone
