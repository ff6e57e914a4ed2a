"""Escape from local minima (troop.core.escape): the stuck test on hand-made distance histories,
the virtual peaks each vehicle alone plans with, the random walk's bounded turns and its stream,
the wrapper's interface. Passino's trap freed: tests/e2e/test_escape.py."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from troop.app.configs import compose_config
from troop.config.schema import EscapeConfig, EscapeStrategy
from troop.core.escape import (
    Escape,
    RandomWalk,
    StuckTest,
    escape_metadata,
    with_escape,
    with_peaks,
)
from troop.core.judge import Verdict, run_seeds
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.seeding import stream
from troop.core.sensing import KnownObstacles, exact
from troop.core.world import Obstacles

PASSINO_SUM = compose_config("scenario=passino", "planner.obstacle_combine=sum")
ESCAPE = PASSINO_SUM.planner.escape  # the shipped values, strategy none


def escape(**values: object) -> EscapeConfig:
    return replace(ESCAPE, **values)


def stuck_flags(
    test: StuckTest, distances: list[list[float]], away: list[bool]
) -> list[list[bool]]:
    """The test's answer at each pose of a (K, m) distance history."""
    return [test.update(np.array(d), np.array(away)).tolist() for d in distances]


def test_stuck_when_the_distance_fell_by_less_than_min_progress_over_the_window() -> None:
    """W = 3, min_progress 0.5: the answer at pose k compares d_k with d_(k-3), from k = 3 on.
    Vehicle 0 closes 0.2 per pose (0.6 over 3: moving), then stalls at 4.4; vehicle 1 closes
    0.5 over 3 poses exactly (not stuck: the test is strict), then 0.45 (stuck); vehicle 2 never
    moves but is not away (at its goal): never stuck."""
    test = StuckTest(window=3, min_progress=0.5, n_vehicles=3)
    distances = [
        [5.0, 3.0, 0.5],
        [4.8, 2.9, 0.5],
        [4.6, 2.8, 0.5],
        [4.4, 2.5, 0.5],  # gains 0.6, 0.5, 0
        [4.4, 2.45, 0.5],  # gains 0.4, 0.45, 0
        [4.4, 2.4, 0.5],  # gains 0.2, 0.4, 0
    ]
    flags = stuck_flags(test, distances, [True, True, False])
    assert flags == [
        [False, False, False],
        [False, False, False],
        [False, False, False],
        [False, False, False],
        [True, True, False],
        [True, True, False],
    ]


def test_a_restarted_history_waits_a_whole_window_before_the_next_answer() -> None:
    """A vehicle restarted at pose 3 (after it escaped) needs W = 2 new distances: it can be
    stuck again at pose 5 at the earliest; the other vehicle is not restarted."""
    test = StuckTest(window=2, min_progress=1.0, n_vehicles=2)
    still = [[4.0, 4.0]] * 3
    assert stuck_flags(test, still, [True, True]) == [[False, False], [False, False], [True, True]]
    test.restart(np.array([True, False]))
    assert stuck_flags(test, still, [True, True]) == [[False, True], [False, True], [True, True]]


def test_virtual_peaks_are_known_to_their_owner_alone() -> None:
    """Two obstacles known to all of three vehicles, one virtual peak dropped by vehicle 1 and
    one by vehicle 2: the known set gains a column per peak, True in its owner's row only."""
    known = KnownObstacles(None, np.array([[0.0, 0.0], [5.0, 5.0]]), np.ones(2), np.full(2, 3.0))
    peaks = Obstacles(np.array([[1.0, 2.0], [3.0, 4.0]]), np.full(2, 0.5), np.full(2, 0.7))
    extended = with_peaks(known, 3, np.array([1, 2]), peaks)
    assert extended.known is not None
    assert extended.known.tolist() == [
        [True, True, False, False],
        [True, True, True, False],
        [True, True, False, True],
    ]
    assert extended.centres.tolist() == [[0, 0], [5, 5], [1, 2], [3, 4]]
    assert extended.widths.tolist() == [1, 1, 0.7, 0.7]
    assert extended.weights.tolist() == [3, 3, 0.5, 0.5]
    owner, peak = extended.within(np.array([[1.0, 2.0]] * 3), 1.0, 4.0)
    assert list(zip(owner.tolist(), peak.tolist(), strict=True)) == [
        (0, 0),
        (1, 0),
        (1, 2),
        (2, 0),
        (2, 3),
    ]


def test_virtual_peaks_join_per_vehicle_estimates() -> None:
    """Each vehicle's own estimates (m, n, D) and widened widths (m, n) gain the peaks too."""
    centres = np.arange(8.0).reshape(2, 2, 2)  # 2 vehicles, 2 obstacles
    known = KnownObstacles(np.ones((2, 2), dtype=bool), centres, np.ones((2, 2)), np.ones(2))
    peaks = Obstacles(np.array([[9.0, 9.0]]), np.array([2.0]), np.array([0.5]))
    extended = with_peaks(known, 2, np.array([0]), peaks)
    assert extended.centres.shape == (2, 3, 2) and extended.widths.shape == (2, 3)
    assert extended.centres[:, 2].tolist() == [[9, 9], [9, 9]]
    assert extended.known is not None and extended.known[:, 2].tolist() == [True, False]


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(
    max_turn=st.floats(0.0, np.pi),
    length=st.integers(1, 6),
    starts=st.lists(st.lists(st.booleans(), min_size=3, max_size=3), min_size=1, max_size=30),
    seed=st.integers(0, 2**32 - 1),
)
def test_the_walk_turns_at_most_max_turn_and_lasts_its_length(
    max_turn: float, length: int, starts: list[list[bool]], seed: int
) -> None:
    """Between two steps of one walk the heading turns by at most max_turn; a walk lasts L
    steps unless a new one starts; headings stay in [0, 2 pi]; the stream draws the
    same numbers whoever walks."""
    scenario = build_scenario(PASSINO_SUM.scenario, 0)
    m = len(starts[0])
    scenario = replace(scenario, starts=np.zeros((m, 2)), steps=np.full(m, 0.1))
    config = escape(walk_steps=length, max_turn=max_turn)
    walk = RandomWalk(config, scenario, PASSINO_SUM.planner.perturbation, stream(seed, "escape"))
    left = np.zeros(m, dtype=int)
    before = walk.heading.copy()
    was = np.zeros(m, dtype=bool)
    for start in map(np.array, starts):
        walking = walk.walk(start)
        left = np.where(start, length, left)
        assert walking.tolist() == (left > 0).tolist()
        left = np.maximum(left - 1, 0)
        turn = np.angle(np.exp(1j * (walk.heading - before)))  # wrapped to (-pi, pi]
        kept = walking & was & ~start
        assert np.all(np.abs(turn[kept]) <= max_turn + 1e-12)
        assert np.all((walk.heading >= 0) & (walk.heading <= 2 * np.pi))  # np.mod rounds
        before, was = walk.heading.copy(), walking
    untouched = stream(seed, "escape")
    untouched.random((len(starts), 2, m))
    assert walk.rng.random() == untouched.random()


def test_a_walk_step_into_a_known_core_takes_the_planners_heading() -> None:
    """A vehicle at the origin walking toward an obstacle at (1, 0) of width 1 (core 1) with a
    step of 0.5 would end 0.5 from its centre: the step takes the planner's heading; walking away
    from it, the walk's heading."""
    base = build_scenario(PASSINO_SUM.scenario, 0)
    scenario = replace(base, starts=np.zeros((2, 2)), steps=np.full(2, 0.5))
    walk = RandomWalk(escape(), scenario, PASSINO_SUM.planner.perturbation, stream(0, "escape"))
    walk.heading = np.array([0.0, np.pi])
    obstacle = exact(Obstacles(np.array([[1.0, 0.0]]), np.ones(1), np.ones(1))).obstacles
    assert walk.into_core(np.zeros((2, 2)), obstacle).tolist() == [True, False]


def test_without_escape_the_planner_is_its_own() -> None:
    scenario = build_scenario(PASSINO_SUM.scenario, 0)
    planner = make_planner(PASSINO_SUM.planner, scenario)
    assert with_escape(planner, ESCAPE, scenario, stream(0, "escape")) is planner
    assert escape_metadata(ESCAPE) == {}


@pytest.mark.parametrize("strategy", ["virtual_obstacle", "random_walk"])
def test_the_wrapper_keeps_the_inner_planners_interface(strategy: str) -> None:
    config = escape(strategy=EscapeStrategy(strategy))
    scenario = build_scenario(PASSINO_SUM.scenario, 0)
    inner = make_planner(PASSINO_SUM.planner, scenario)
    planner = with_escape(inner, config, scenario, stream(0, "escape"))
    assert isinstance(planner, Escape)
    assert planner.contour is inner.contour and planner.perturbation is inner.perturbation
    virtual = strategy == "virtual_obstacle"
    own = ("obstacle_weight", "obstacle_width") if virtual else ("walk_steps", "max_turn")
    entry = planner.log_metadata()["escape"]
    assert entry == {
        "strategy": strategy,
        "window": config.window,
        "min_progress": config.min_progress,
        "goal_zone": config.goal_zone,
        **{key: getattr(config, key) for key in own},
    }
    assert planner.log_metadata() == inner.log_metadata() | {"escape": entry}


@pytest.mark.parametrize(
    ("planner", "seed", "freed_by"),
    [
        ("khatib", 110, ("virtual_obstacle", "random_walk")),  # a local minimum of Khatib's field
        ("orca", 111, ("random_walk",)),  # stopped for good in front of an obstacle group
    ],
)
def test_escape_frees_the_other_planners_on_open_field(
    planner: str, seed: int, freed_by: tuple[str, ...]
) -> None:
    """Escape wraps any planner: open_field runs in which a vehicle of `planner` stays stuck
    (all found in the held-out comparison) succeed with the strategies that free them."""

    def verdict(strategy: str) -> Verdict:
        config = compose_config(
            "scenario=open_field", f"planner={planner}", f"planner/escape={strategy}"
        )
        return run_seeds(config, [seed])[0]

    assert not verdict("none").arrived
    for strategy in freed_by:
        assert verdict(strategy).success
