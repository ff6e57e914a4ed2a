"""Whose cost vectors run.mcap records (record.costs): a list, the default first few, or none;
the poses of every vehicle are logged whatever the selection."""

from __future__ import annotations

from support.cli import Cli, assert_ok
from support.mcap_log import read_log


def test_listed_vehicles_have_their_cost_vectors_logged(cli: Cli) -> None:
    result = cli(
        "scenario=swarm",
        "scenario.layout.n_vehicles=30",
        "scenario.max_steps=4",
        "record.rrd=false",
        "record.costs.vehicles=listed",
        "record.costs.listed=[29,2,11]",
    )
    assert_ok(result)
    log = read_log(cli.run_dir / "run.mcap")
    assert log.metadata["troop.world"]["cost_vehicles"] == [2, 11, 29]
    assert len(log.costs) == 4
    for message in log.costs:
        assert [v.vehicle for v in message.decoded.vehicles] == [2, 11, 29]
    assert all(len(message.decoded.poses) == 30 for message in log.poses)


def test_default_selection_keeps_large_troops_small(cli: Cli) -> None:
    result = cli("scenario=swarm", "scenario.layout.n_vehicles=20", "scenario.max_steps=2")
    assert_ok(result)
    log = read_log(cli.run_dir / "run.mcap")
    assert log.metadata["troop.world"]["cost_vehicles"] == list(range(8))
    assert [v.vehicle for v in log.costs[0].decoded.vehicles] == list(range(8))


def test_recording_no_cost_vectors_works(cli: Cli) -> None:
    result = cli("record.costs.first=0", "scenario.max_steps=5")
    assert_ok(result)
    log = read_log(cli.run_dir / "run.mcap")
    assert all(len(m.decoded.vehicles) == 0 for m in log.costs) and len(log.costs) == 5
