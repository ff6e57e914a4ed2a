"""troop.core.planners.khatib: the attractive and FIRAS potentials by hand, their gradients
against central finite differences (hypothesis), the descent in an empty world, the logged map."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from troop.app.configs import compose_config
from troop.config.schema import KhatibPlannerConfig, ScenarioConfig
from troop.core.loop import simulate
from troop.core.planners import make_planner
from troop.core.planners.base import EntryTerms
from troop.core.planners.khatib import (
    RHO_FLOOR,
    KhatibPlanner,
    attractive,
    descent_headings,
    firas,
    goal_weighted,
    potential_terms,
)
from troop.core.scenario import build_scenario
from troop.core.seeding import stream
from troop.core.sensing import exact
from troop.core.world import Obstacles
from troop.log_contract import TERMS

SHIPPED = compose_config("planner=khatib").planner
assert isinstance(SHIPPED, KhatibPlannerConfig)
PROFILE = settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.filter_too_much],
)


def khatib(**values: float) -> KhatibPlannerConfig:
    return replace(SHIPPED, **values)


def obstacles(centres: list[list[float]], widths: list[float]) -> Obstacles:
    return Obstacles(np.array(centres, float), np.full(len(widths), 5.0), np.array(widths, float))


# --- the potentials by hand ------------------------------------------------------------------


def test_attractive_is_quadratic_within_the_switch_distance_and_conic_beyond() -> None:
    # k_att = 2, d* = 1, goal at 0: (0.5, 0) is inside, (3, 4) is 5 away
    got = attractive(np.array([[0.5, 0.0], [3.0, 4.0]]), np.zeros((2, 2)), 2.0, 1.0)
    np.testing.assert_allclose(got[0], [0.5 * 2 * 0.25, 2 * 0.5, 0.0])  # 1/2 k d^2, k (x - g)
    np.testing.assert_allclose(got[1], [2 * 1 * 5 - 0.5 * 2 * 1, 1.2, 1.6])  # k d* d - ..., k d* u


def test_firas_by_hand_outside_and_inside_the_disc() -> None:
    # a disc of radius 1 at the origin, eta = 2, rho_0 = 1
    gaps = np.array([[1.5, 0.0], [0.0, 1.25], [0.0, 2.5], [0.5, 0.0]])
    got = firas(gaps, np.ones(4), 2.0, 1.0)
    np.testing.assert_allclose(got[0], [0.5 * 2 * (2 - 1) ** 2, -2 * 1 / 0.25, 0.0])  # rho 0.5
    np.testing.assert_allclose(got[1], [0.5 * 2 * (4 - 1) ** 2, 0.0, -2 * 3 / 0.0625])  # rho 1/4
    np.testing.assert_array_equal(got[2], [0.0, 0.0, 0.0])  # rho 1.5 > rho_0
    floor = RHO_FLOOR * 1.0  # inside: rho floored, the push outward (-grad along +x), finite
    excess = 1 / floor - 1
    np.testing.assert_allclose(got[3], [0.5 * 2 * excess**2, -2 * excess / floor**2, 0.0])
    centre = firas(np.zeros((1, 2)), np.ones(1), 2.0, 1.0)
    assert np.isfinite(centre).all() and (centre[0, 1:] == 0).all()  # no direction at the centre


def test_the_terms_of_a_vehicle_by_a_disc_and_a_neighbour() -> None:
    config = khatib(
        k_att=1.0, switch_distance=10.0, eta=2.0, rho_0=1.0, core=1.0,
        eta_neighbour=2.0, rho_0_neighbour=1.0, vehicle_clearance=0.5, goal_power=0.0,
    )  # fmt: skip
    positions = np.array([[1.5, 0.0], [1.5, 1.0]])
    targets = np.array([[1.5, 2.0], [1.5, 3.0]])
    world = exact(obstacles([[0.0, 0.0]], [1.0]))  # disc radius core x v = 1
    terms = potential_terms(positions, positions, targets, world, config)
    assert isinstance(terms, EntryTerms)
    np.testing.assert_allclose(terms.goal, [[2.0, 0.0, -2.0], [2.0, 0.0, -2.0]])
    # vehicle 0: rho 0.5 from the disc; vehicle 1: sqrt(3.25) - 1 = 0.80 < rho_0
    rho = np.hypot(1.5, 1.0) - 1.0
    np.testing.assert_allclose(terms.obstacle[0], [1.0, -8.0, 0.0])
    expected = -2 * (1 / rho - 1) / rho**2 * np.array([1.5, 1.0]) / np.hypot(1.5, 1.0)
    np.testing.assert_allclose(terms.obstacle[1], [(1 / rho - 1) ** 2, *expected])
    # the neighbours are 1 apart, discs of 0.5: rho 0.5 each, pushed apart along y
    np.testing.assert_allclose(terms.neighbour, [[1.0, 0.0, 8.0], [1.0, 0.0, -8.0]])
    total = terms.goal + terms.obstacle + terms.neighbour
    np.testing.assert_allclose(terms.composite, total)
    assert terms.chosen.tolist() == [0, 0]  # no direction is chosen among the entries


def test_ge_and_cui_weight_the_repulsion_by_a_power_of_the_goal_distance() -> None:
    term = np.array([[1.0, -8.0, 0.0]])  # U, grad U at x = (1.5, 0), goal 2 away
    x, g = np.array([[1.5, 0.0]]), np.array([[1.5, 2.0]])
    # U d^2 = 4; grad U d^2 + 2 U d^0 (x - g) = (-32, 0) + (0, -4)
    np.testing.assert_allclose(goal_weighted(term, x, g, 2.0), [[4.0, -32.0, -4.0]])
    assert goal_weighted(term, x, g, 0.0) is term  # n = 0: Khatib's own


# --- gradients against finite differences -----------------------------------------------------


def coordinates(rows: int, low: float = -4.0, high: float = 4.0) -> st.SearchStrategy[np.ndarray]:
    return hnp.arrays(float, (rows, 2), elements=st.floats(low, high))


@PROFILE
@given(
    positions=coordinates(3),
    predicted=coordinates(3),
    targets=coordinates(3),
    centres=coordinates(3),
    widths=hnp.arrays(float, 3, elements=st.floats(0.3, 1.5)),
    config=st.builds(
        khatib,
        k_att=st.floats(0.1, 3.0),
        switch_distance=st.floats(0.5, 5.0),
        eta=st.floats(0.0, 2.0),
        rho_0=st.floats(0.3, 3.0),
        core=st.sampled_from([0.5, 1.0]),
        eta_neighbour=st.floats(0.0, 2.0),
        rho_0_neighbour=st.floats(0.3, 2.0),
        vehicle_clearance=st.sampled_from([0.0, 0.5]),
        goal_power=st.sampled_from([0.0, 1.0, 2.0]),
    ),
)
def test_every_terms_gradient_is_the_central_difference_of_its_potential(
    positions: np.ndarray,
    predicted: np.ndarray,
    targets: np.ndarray,
    centres: np.ndarray,
    widths: np.ndarray,
    config: KhatibPlannerConfig,
) -> None:
    """Away from the floor of rho (where U is flat but the push is kept), at random poses."""
    disc = np.linalg.norm(positions[:, None] - centres, axis=-1) - config.core * widths
    apart = np.linalg.norm(positions[:, None] - predicted, axis=-1) - config.vehicle_clearance
    np.fill_diagonal(apart, np.inf)  # a vehicle does not repel itself
    assume(disc.min() > 2 * RHO_FLOOR * config.rho_0)
    assume(apart.min() > 2 * RHO_FLOOR * config.rho_0_neighbour)
    assume(np.linalg.norm(positions - targets, axis=1).min() > 0.1)
    # U is C1 but not C2 where rho = rho_0: a central difference of step h across it is off by
    # about h U'' (2.5e-5 for two neighbours at rho_0 = 0.375): keep h's stencil off it
    assume(np.abs(disc - config.rho_0).min() > 1e-3)
    assume(np.abs(apart - config.rho_0_neighbour).min() > 1e-3)
    world = exact(Obstacles(centres, np.ones(3), widths))

    def potentials(x: np.ndarray) -> np.ndarray:  # (4, m): each term's U
        terms = potential_terms(x, predicted, targets, world, config)
        return np.stack([getattr(terms, term)[:, 0] for term in TERMS])

    terms = potential_terms(positions, predicted, targets, world, config)
    h = 1e-6
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        central = (potentials(positions + step) - potentials(positions - step)) / (2 * h)
        for t, term in enumerate(TERMS):
            analytic = getattr(terms, term)[:, 1 + axis]
            scale = 1.0 + np.abs(analytic)
            np.testing.assert_allclose(
                central[t] / scale, analytic / scale, atol=2e-5, err_msg=term
            )


# --- the descent -----------------------------------------------------------------------------


def test_where_the_gradient_vanishes_a_vehicle_heads_for_its_goal() -> None:
    zero = np.zeros((2, 3))
    composite = np.array([[0.0, 0.0, 0.0], [1.0, 3.0, -4.0]])
    terms = EntryTerms(zero, zero, zero, composite)
    headings = descent_headings(terms, np.zeros((2, 2)), np.array([[0.0, -2.0], [5.0, 5.0]]))
    np.testing.assert_allclose(headings, [-np.pi / 2, np.arctan2(4.0, -3.0)])


def test_a_vehicle_in_an_empty_world_goes_straight_to_its_goal(
    arrival_scenario: Callable[..., ScenarioConfig],
) -> None:
    config = arrival_scenario(starts=[[0.0, 0.0]], goals=[[3.0, 4.0]], vehicle_goal=[0])
    scenario = build_scenario(config, 0)
    records = list(simulate(scenario, make_planner(SHIPPED, scenario), stream(0, "perturbation")))
    path = np.stack([r.positions[0] for r in records])
    np.testing.assert_allclose(4.0 * path[:, 0] - 3.0 * path[:, 1], 0.0, atol=1e-12)  # on the line
    np.testing.assert_allclose(np.linalg.norm(path, axis=1), 0.1 * np.arange(len(path)))
    assert len(records) - 1 == 40  # 5 - 40 x 0.1 = 1: the goal tolerance


# --- what it logs ----------------------------------------------------------------------------


def test_the_logged_map_is_the_firas_sum_capped() -> None:
    planner = KhatibPlanner(khatib(eta=2.0, rho_0=1.0, core=1.0))
    points = np.array([[[1.5, 0.0], [3.0, 0.0]], [[0.5, 0.0], [1.2, 0.0]]])
    field = planner.obstacle_field(points, obstacles([[0.0, 0.0]], [1.0]))
    cap = 0.5 * 2.0 * 3.0**2  # U at rho = rho_0 / 4
    np.testing.assert_allclose(field, [[1.0, 0.0], [cap, cap]])  # rho 0.5, 2, inside, 0.2


def test_its_metadata_names_the_decision_entries_and_it_has_no_contour() -> None:
    planner = KhatibPlanner(SHIPPED)
    assert planner.contour is None
    metadata = planner.log_metadata()
    assert metadata["decision"] == {"kind": "potential", "entries": ["U", "dU/dx", "dU/dy"]}
    assert metadata["eta"] == SHIPPED.eta
    assert planner.perturbation.enabled is False


@pytest.mark.parametrize("seed", [0, 3])
def test_the_shipped_config_takes_two_groups_home(seed: int) -> None:
    config = compose_config("planner=khatib", f"seed={seed}")
    scenario = build_scenario(config.scenario, seed)
    planner = make_planner(config.planner, scenario)
    records = list(simulate(scenario, planner, stream(seed, "perturbation")))
    assert records[-1].arrived.all()
