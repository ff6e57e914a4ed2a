"""Bad input: one clear message (one line for troop's own checks), no traceback, nothing written."""

from __future__ import annotations

import pytest
from support.cli import Cli, assert_ok, output
from support.mcap_log import read_log

HYDRA, TROOP = 1, 2  # exit codes: Hydra's composition errors, troop's own checks

BAD_INPUT = [
    pytest.param(["seed=abc"], HYDRA, ["seed", "abc"], id="seed-not-int"),
    pytest.param(["planner.foo=1"], HYDRA, ["planner.foo"], id="unknown-key"),
    pytest.param(["+planner.foo=1"], TROOP, ["planner.foo", "unknown key"], id="added-key"),
    pytest.param(["scenario=nope"], HYDRA, ["scenario/nope", "two_groups"], id="no-scenario"),
    pytest.param(["planner.n_directions=2"], TROOP, ["planner.n_directions"], id="n-directions"),
    pytest.param(["planner.contour_radius=0"], TROOP, ["planner.contour_radius"], id="radius"),
    pytest.param(["scenario.step_range=[0.3,0.1]"], TROOP, ["scenario.step_range"], id="range"),
    pytest.param(
        ["scenario.starts=[[100,0],[0,0],[1,1],[2,2]]"], None, ["scenario.starts[0]"], id="outside"
    ),
    pytest.param(
        ["scenario.starts=[[100.0,0.0],[0.0,0.0],[1.0,1.0],[2.0,2.0]]"],
        TROOP,
        ["scenario.starts[0]", "inside the workspace", "[100.0, 0.0]"],
        id="outside-float",
    ),
    pytest.param(["scenario.vehicle_goal=[0,0,1]"], TROOP, ["scenario.vehicle_goal"], id="goals"),
    pytest.param(
        ["scenario.obstacles.count=60", "scenario.obstacles.gap=5"],
        TROOP,
        ["scenario.obstacles", "60"],
        id="no-room",
    ),
]


@pytest.mark.parametrize(("overrides", "code", "words"), BAD_INPUT)
def test_bad_input_is_one_clear_message(
    cli: Cli, overrides: list[str], code: int | None, words: list[str]
) -> None:
    result = cli(*overrides, "scenario.max_steps=5")
    assert result.returncode != 0, output(result)
    if code is not None:
        assert result.returncode == code, output(result)
    assert "Traceback" not in output(result)
    for word in words:
        assert word in result.stderr, result.stderr
    if code == TROOP:
        assert result.stderr.startswith("troop: error: ")
        assert result.stderr.count("\n") == 1, result.stderr  # one line
    assert not (cli.run_dir / "run.mcap").exists()
    assert not (cli.run_dir / "timing.json").exists()


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("planner.contour_radius=inf", "planner.contour_radius"),
        ("planner.w_goal=inf", "planner.w_goal"),
        ("scenario.dt=inf", "scenario.dt"),
        ("record.map_cells=100000", "record.map_cells"),
        ("scenario.layout.n_vehicles=5", "scenario.layout.n_vehicles"),
        ("scenario.obstacles.region.lower=[-30,-30]", "scenario.obstacles.region"),
    ],
)
def test_more_bad_values_are_refused_in_one_line(cli: Cli, override: str, key: str) -> None:
    result = cli(override)
    assert result.returncode == 2, output(result)
    assert "Traceback" not in output(result)
    assert f"troop: error: {key}" in result.stderr
    assert not (cli.run_dir / "run.mcap").exists()
    assert not (cli.run_dir / "run.rrd").exists()


def test_a_listed_vehicle_that_does_not_exist_is_refused(cli: Cli) -> None:
    result = cli("record.costs.vehicles=listed", "record.costs.listed=[1,4]")
    assert result.returncode == 2
    assert "record.costs.listed[1]: expected a vehicle index below 4, got 4" in result.stderr
    assert "Traceback" not in output(result)
    assert not (cli.run_dir / "run.mcap").exists()


def test_integer_coordinates_are_accepted(cli: Cli) -> None:
    """`[[-4, -12], ...]` means the same as `[[-4.0, -12.0], ...]` (as for step_range=[0,1])."""
    result = cli("scenario.starts=[[-4,-12],[-1,-12],[1,-12],[4,-12]]", "scenario.max_steps=5")
    assert_ok(result)
    assert read_log(cli.run_dir / "run.mcap").positions()[0].tolist() == [
        [-4.0, -12.0],
        [-1.0, -12.0],
        [1.0, -12.0],
        [4.0, -12.0],
    ]
