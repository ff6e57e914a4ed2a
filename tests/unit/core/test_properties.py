"""Properties of the step over random configs (hypothesis): no NaN, every pose inside the
workspace, each vehicle's displacement bounded, arrived vehicles holding still, determinism.

The bound on a vehicle's displacement in one step, |x_i(k+1) - x_i(k)| <= B_i:

- the planner's move is lambda_i along the chosen direction, the perturbation at most
  f lambda_i (one-sided: f lambda U, U in [0, 1); symmetric: f lambda (2U - 1)), so together at
  most lambda_i (1 + f) (f = 0 when the perturbation is off);
- the safe-distance shift (troop.core.behaviour.safe_distance_shift) gives each pair (i, j)
  closer than d_s the shift s = sqrt(d_s^2 - minor^2) - major along its major axis, with
  major, minor >= 0, so 0 < s <= d_s; vehicle i takes at most all of s (half when both move,
  all when j has arrived) from each pair it is in, and it is in at most m - 1 pairs: the shift
  of vehicle i is at most (m - 1) d_s;
- clamping into the box never lengthens the step: the previous pose is inside the box and the
  projection onto a box is 1-Lipschitz.

So B_i = lambda_i (1 + f) + (m - 1) d_s. With clamp_at=start a pose is clamped when its step
begins: every pose k < K is inside the workspace, the final pose K is left as the last step put
it (as Passino's loop does), so only poses 0..K-1 are checked there.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support.runs import simulated

from troop.app.configs import compose_config
from troop.config.rules import validate
from troop.config.schema import (
    BoxConfig,
    ClampAt,
    Config,
    ContourPlannerConfig,
    GoalCost,
    ObstacleCombine,
    PerturbationSide,
)
from troop.core.scenario import build_scenario
from troop.errors import ScenarioError

BASE = compose_config("scenario.obstacles.region=null")  # composed once: two_groups, paper
PROFILE = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,  # the same examples on every machine, no example database
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def point(half: float) -> st.SearchStrategy[list[float]]:
    coordinate = st.floats(-half, half, allow_nan=False)
    return st.lists(coordinate, min_size=2, max_size=2)


@st.composite
def configs(draw: st.DrawFn) -> Config:
    """A checked Config: a small troop in a random box, random planner weights and widths."""
    half = draw(st.sampled_from([3.0, 6.0, 12.0]))  # small boxes make clamping matter
    m = draw(st.integers(1, 6))
    goals = draw(st.lists(point(half), min_size=1, max_size=3))
    low = draw(st.floats(0.01, 0.6))
    obstacles = replace(
        BASE.scenario.obstacles,
        count=draw(st.integers(0, 5)),
        width_range=[0.3, draw(st.floats(0.3, 1.2))],
        weight_range=[0.5, draw(st.floats(0.5, 8.0))],
        gap=0.0,
        clearance=0.0,
        region=None,
    )
    scenario = replace(
        BASE.scenario,
        name="property",
        workspace=BoxConfig(lower=[-half, -half], upper=[half, half]),
        starts=draw(st.lists(point(half), min_size=m, max_size=m)),
        goals=goals,
        vehicle_goal=draw(st.lists(st.integers(0, len(goals) - 1), min_size=m, max_size=m)),
        step_range=[low, low + draw(st.floats(0.0, 0.6))],
        safe_distance=draw(st.sampled_from([0.0, 0.3, 0.8, 1.5])),
        goal_tolerance=draw(st.sampled_from([None, 0.3, 1.0])),
        max_steps=draw(st.integers(3, 25)),
        clamp_at=draw(st.sampled_from(ClampAt)),
        obstacles=obstacles,
    )
    assert isinstance(BASE.planner, ContourPlannerConfig)
    perturbation = replace(
        BASE.planner.perturbation,
        enabled=draw(st.booleans()),
        fraction=draw(st.floats(0.0, 1.0)),
        side=draw(st.sampled_from(PerturbationSide)),
    )
    planner = replace(
        BASE.planner,
        n_directions=draw(st.integers(3, 90)),
        contour_radius=draw(st.floats(0.1, 3.0)),
        w_obstacle=draw(st.floats(0.0, 5.0)),
        obstacle_combine=draw(st.sampled_from(ObstacleCombine)),
        obstacle_cutoff=draw(st.sampled_from([None, 2.0, 4.0])),
        w_goal=draw(st.floats(0.0, 5.0)),
        goal_cost=draw(st.sampled_from(GoalCost)),
        w_neighbour=draw(st.floats(0.0, 3.0)),
        neighbour_width=draw(st.floats(0.1, 2.0)),
        perturbation=perturbation,
    )
    config = replace(BASE, seed=draw(st.integers(0, 2**32 - 1)), scenario=scenario, planner=planner)
    validate(config)
    return config


@PROFILE
@given(configs())
def test_the_step_keeps_its_invariants(config: Config) -> None:
    try:
        scenario = build_scenario(config.scenario, config.seed)
    except ScenarioError:  # obstacles that find no room: not a run
        return
    tally, positions, records = simulated(scenario, config.planner, config.seed)
    assert isinstance(config.planner, ContourPlannerConfig)
    workspace = scenario.world.workspace

    # no NaN (or inf) anywhere the loop hands out
    assert np.isfinite(positions).all()
    assert all(np.isfinite(r.headings).all() for r in records)
    assert all(np.isfinite(r.costs.composite).all() for r in records if r.costs is not None)

    # inside the workspace (clamp_at=start: every pose at which a step begins)
    checked = positions if scenario.clamp_at is ClampAt.end else positions[:-1]
    assert workspace.contains(checked).all()

    # each step is at most lambda_i (1 + f) + (m - 1) d_s long; arrived vehicles hold still
    perturbation = config.planner.perturbation
    f = perturbation.fraction if perturbation.enabled else 0.0
    bound = scenario.steps * (1.0 + f) + (scenario.n_vehicles - 1) * scenario.safe_distance
    lengths = np.linalg.norm(np.diff(positions, axis=0), axis=-1)  # (K, m)
    assert (lengths <= bound + 1e-9).all(), (lengths.max(axis=0), bound)
    arrived = np.array([r.arrived for r in records[:-1]], dtype=bool).reshape(lengths.shape)
    assert (lengths[arrived] == 0.0).all()
    assert tally.steps == len(records) - 1 <= scenario.max_steps


@settings(PROFILE, max_examples=15)
@given(configs())
def test_the_same_config_and_seed_give_the_same_trajectory(config: Config) -> None:
    try:
        first, second = (build_scenario(config.scenario, config.seed) for _ in range(2))
    except ScenarioError:
        return
    _, a, _ = simulated(first, config.planner, config.seed)
    _, b, _ = simulated(second, config.planner, config.seed)
    np.testing.assert_array_equal(a, b)  # bit for bit
