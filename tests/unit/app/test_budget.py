"""troop.app.budget: the memory a run needs, estimated from its config before any allocation;
a refusal names the key to lower and the way to force it."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from troop.app.budget import BASE, FORCE, available_memory, check_memory, estimate
from troop.config.schema import Config
from troop.errors import UserError

GB = 2**30


@pytest.mark.parametrize(
    "overrides",
    [(), ("scenario=passino",), ("scenario=swarm",), ("record.costs.vehicles=all",)],
)
def test_the_shipped_scenarios_fit_in_two_gigabytes(
    compose_config: Callable[..., Config], overrides: tuple[str, ...]
) -> None:
    check_memory(compose_config(*overrides), available=2 * GB)


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (("planner.n_directions=1000000000",), "planner.n_directions"),
        (("scenario=swarm", "scenario.layout.n_vehicles=100000000"), "scenario.layout.n_vehicles"),
        (("record.map_cells=4000",), "record.map_cells"),
        (("scenario.obstacles.count=100000",), "scenario.obstacles.count"),
        (("scenario=moving", "scenario.max_steps=100000000"), "scenario.max_steps"),
        (
            ("scenario=swarm", "record.costs.vehicles=all", "scenario.layout.n_vehicles=200000"),
            "record.costs.vehicles",
        ),
    ],
)
def test_the_largest_term_names_the_key_to_lower(
    compose_config: Callable[..., Config], overrides: tuple[str, ...], key: str
) -> None:
    config = compose_config(*overrides)
    assert estimate(config)[0].key == key
    with pytest.raises(UserError, match=rf"^{key}: this run needs about .* {FORCE}=1"):
        check_memory(config, available=4 * GB)


def test_the_estimate_errs_high_on_a_measured_run(compose_config: Callable[..., Config]) -> None:
    """Measured peak RSS (README, Bounds): two_groups with 800000 directions and 5 steps peaked
    at 1.4 GB; a 2000 x 2000 map at 3.9 GB to 4.1 GB."""
    directions = compose_config("planner.n_directions=800000", "scenario.max_steps=5")
    assert BASE + sum(t.bytes for t in estimate(directions)) > 1.4 * GB
    big_map = compose_config("record.map_cells=2000", "scenario.max_steps=5")
    assert BASE + sum(t.bytes for t in estimate(big_map)) > 4.1 * GB


def test_the_sensing_the_recorders_hold_is_counted(
    compose_config: Callable[..., Config],
) -> None:
    """Measured: a swarm of 1000 vehicles sensing 40 obstacles over 300 steps peaked 30 MB
    above the same run with full knowledge (0.40 GB against 0.37 GB, README Bounds)."""
    overrides = ("scenario=swarm", "scenario.max_steps=300", "scenario.obstacles.count=40")
    full = sum(t.bytes for t in estimate(compose_config(*overrides)))
    sensed = sum(t.bytes for t in estimate(compose_config(*overrides, "sensing=local")))
    assert sensed - full > 30 * 2**20


def test_force_runs_it_anyway(
    compose_config: Callable[..., Config], monkeypatch: pytest.MonkeyPatch
) -> None:
    config = compose_config("planner.n_directions=1000000000")
    monkeypatch.setenv(FORCE, "1")
    check_memory(config, available=GB)  # no refusal


def test_available_memory_is_read() -> None:
    room = available_memory()
    assert room is not None and room > 0


def world_bytes(config: Config) -> dict[str, int]:
    """The sensing and moving-obstacle terms of the estimate, by their key to lower."""
    return {
        term.key: term.bytes
        for term in estimate(config)
        if term.what.startswith(("sensing memory", "moving obstacles"))
    }


def test_sensing_and_moving_obstacles_are_estimated_only_when_on(
    compose_config: Callable[..., Config],
) -> None:
    """Off (full knowledge, static obstacles) they cost nothing; a vehicle's own memory holds
    (vehicles x obstacles x D) estimates, a shared one (obstacles x D); the track holds
    (max_steps x obstacles x D) centres."""
    swarm = ("scenario=swarm", "scenario.layout.n_vehicles=10000", "scenario.obstacles.count=500")
    assert world_bytes(compose_config(*swarm)) == {}
    own = compose_config(*swarm, "sensing=local", "sensing.memory=own")
    shared = compose_config(*swarm, "sensing=local")
    assert world_bytes(own) == {"scenario.layout.n_vehicles": 10000 * 500 * 2 * 96}
    assert world_bytes(shared) == {"scenario.obstacles.count": 500 * 2 * 96}
    moving = compose_config(
        "scenario=moving", "scenario.max_steps=1000000", "scenario.obstacles.count=500"
    )
    assert world_bytes(moving) == {"scenario.max_steps": 1000000 * (500 * 2 * 8 + 144)}


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (
            (
                "scenario=swarm",
                "scenario.layout.n_vehicles=200000",
                "scenario.obstacles.count=500",
                "sensing=local",
                "sensing.memory=own",
                "record.metrics=false",
            ),
            "scenario.layout.n_vehicles",
        ),
        (
            ("scenario=moving", "scenario.max_steps=2000000000", "record.metrics=false"),
            "scenario.max_steps",
        ),
    ],
)
def test_sensing_memory_and_a_long_track_are_refused_by_their_key(
    compose_config: Callable[..., Config], overrides: tuple[str, ...], key: str
) -> None:
    """Each is the run's largest term here; the refusal names the key that drives it."""
    config = compose_config(*overrides)
    assert estimate(config)[0].what.startswith(("sensing memory", "moving obstacles"))
    with pytest.raises(UserError, match=rf"^{key}: this run needs about"):
        check_memory(config, available=4 * GB)


def test_the_world_terms_err_high_on_measured_runs(compose_config: Callable[..., Config]) -> None:
    """Measured peak RSS (/usr/bin/time): 20000 vehicles with their own memory of 100 obstacles
    (position noise, 3 steps) peaked 262 MiB above the same run with full knowledge; 4 vehicles
    among 1000 moving obstacles for 20000 steps, 304 MiB above the same run static."""
    swarm = ("scenario=swarm", "scenario.layout.n_vehicles=20000", "scenario.obstacles.count=100")
    own = compose_config(*swarm, "sensing=local", "sensing.memory=own")
    assert world_bytes(own)["scenario.layout.n_vehicles"] > 262 * 2**20
    long_run = (
        "scenario.obstacles.count=1000",
        "scenario.obstacles.width_range=[0.1,0.2]",
        "scenario.obstacles.gap=0.05",
        "scenario.goal_tolerance=null",
        "scenario.max_steps=20000",
        "record.map_cells=20",
    )
    moving = compose_config("scenario=moving", *long_run)
    assert world_bytes(moving)["scenario.max_steps"] > 304 * 2**20
