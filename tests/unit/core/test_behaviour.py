"""troop.core.behaviour: the artificial perturbation (Steps 13-14) and the safe-distance shift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from troop.config.schema import PerturbationConfig, PerturbationSide
from troop.core.behaviour import draw_perturbation, safe_distance_shift

DRAWS = 4000
STEPS = np.array([0.1, 0.2, 0.15, 1.0, 10.0])


def many_draws(
    side: PerturbationSide, fraction: float, seed: int = 5
) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    config = PerturbationConfig(enabled=True, fraction=fraction, side=side)
    draws = [draw_perturbation(rng, STEPS, config) for _ in range(DRAWS)]
    lengths = np.array([d[0] for d in draws])  # (DRAWS, m)
    angles = np.array([d[1] for d in draws])
    return lengths, angles


# --- draw_perturbation -----------------------------------------------------------------------


@pytest.mark.parametrize("fraction", [0.1, 0.5])
def test_one_sided_bounds(fraction):
    lengths, angles = many_draws(PerturbationSide.one_sided, fraction)
    assert lengths.shape == angles.shape == (DRAWS, len(STEPS))
    limit = fraction * STEPS  # per vehicle: f * lambda_i
    assert np.all(lengths >= 0.0)
    assert np.all(lengths < limit)
    assert np.all(angles >= 0.0)
    assert np.all(angles < 2.0 * math.pi)
    # the draws fill the ranges (a wrong scale, e.g. the same lambda for all, would not)
    assert np.all(lengths.max(axis=0) > 0.99 * limit)
    assert np.all(lengths.min(axis=0) < 0.01 * limit)
    assert angles.max() > 0.99 * 2.0 * math.pi
    assert angles.min() < 0.01 * 2.0 * math.pi


@pytest.mark.parametrize("fraction", [0.1, 0.5])
def test_symmetric_bounds(fraction):
    lengths, angles = many_draws(PerturbationSide.symmetric, fraction)
    limit = fraction * STEPS
    assert np.all(lengths > -limit)
    assert np.all(lengths < limit)
    assert np.all(angles > -2.0 * math.pi)
    assert np.all(angles < 2.0 * math.pi)
    assert np.all(lengths.max(axis=0) > 0.98 * limit)
    assert np.all(lengths.min(axis=0) < -0.98 * limit)
    assert angles.max() > 0.98 * 2.0 * math.pi
    assert angles.min() < -0.98 * 2.0 * math.pi
    # about half of the draws on each side
    assert 0.45 < np.mean(lengths < 0.0) < 0.55
    assert 0.45 < np.mean(angles < 0.0) < 0.55


@pytest.mark.parametrize("side", list(PerturbationSide))
def test_draws_for_every_vehicle(side):
    m = 6
    steps = np.full(m, 0.1)
    rng = np.random.default_rng(42)
    lengths, angles = draw_perturbation(rng, steps, PerturbationConfig(True, 0.1, side))
    assert lengths.shape == angles.shape == (m,)
    # every vehicle gets its own draws, not one shared value
    assert len(set(lengths.tolist())) == m
    assert len(set(angles.tolist())) == m
    # one length and one angle per vehicle: exactly 2 m uniforms taken from the stream
    reference = np.random.default_rng(42)
    reference.random(2 * m)
    assert rng.random() == reference.random()


def test_a_disabled_perturbation_still_draws():
    # the stream must not depend on the switch (nor on which vehicles have arrived)
    steps = np.full(3, 0.1)
    on, off = np.random.default_rng(1), np.random.default_rng(1)
    draw_perturbation(on, steps, PerturbationConfig(True, 0.1, PerturbationSide.one_sided))
    draw_perturbation(off, steps, PerturbationConfig(False, 0.1, PerturbationSide.one_sided))
    assert on.random() == off.random()


# --- safe_distance_shift ---------------------------------------------------------------------

BOTH = np.array([True, True])


def test_pair_closer_than_safe_moves_apart_along_x_each_half():
    positions = np.array([[0.0, 0.0], [0.3, 0.1]])
    moved = safe_distance_shift(positions, BOTH, 0.8)
    # |dx| = 0.3 > |dy| = 0.1: shift along x by s = sqrt(0.8^2 - 0.1^2) - 0.3, half each
    s = math.sqrt(0.64 - 0.01) - 0.3
    assert moved[0].tolist() == pytest.approx([-s / 2, 0.0], abs=1e-12)
    assert moved[1].tolist() == pytest.approx([0.3 + s / 2, 0.1], abs=1e-12)
    assert math.dist(moved[0], moved[1]) == pytest.approx(0.8, abs=1e-12)
    assert positions.tolist() == [[0.0, 0.0], [0.3, 0.1]]  # the input is left alone


def test_pair_with_larger_y_separation_moves_along_y():
    positions = np.array([[1.0, 1.0], [1.1, 1.5]])
    moved = safe_distance_shift(positions, BOTH, 0.8)
    s = math.sqrt(0.64 - 0.01) - 0.5
    assert moved[0].tolist() == pytest.approx([1.0, 1.0 - s / 2], abs=1e-12)
    assert moved[1].tolist() == pytest.approx([1.1, 1.5 + s / 2], abs=1e-12)
    assert math.dist(moved[0], moved[1]) == pytest.approx(0.8, abs=1e-12)


def test_pair_in_the_negative_direction_moves_apart_not_together():
    # vehicle 1 is to the LEFT of vehicle 0
    positions = np.array([[0.0, 0.0], [-0.3, 0.1]])
    moved = safe_distance_shift(positions, BOTH, 0.8)
    s = math.sqrt(0.63) - 0.3
    assert moved[0].tolist() == pytest.approx([s / 2, 0.0], abs=1e-12)
    assert moved[1].tolist() == pytest.approx([-0.3 - s / 2, 0.1], abs=1e-12)
    assert math.dist(moved[0], moved[1]) == pytest.approx(0.8, abs=1e-12)


def test_only_the_movable_vehicle_moves_and_takes_the_whole_shift():
    positions = np.array([[0.0, 0.0], [0.3, 0.1]])
    s = math.sqrt(0.63) - 0.3

    moved = safe_distance_shift(positions, np.array([False, True]), 0.8)
    assert moved[0].tolist() == [0.0, 0.0]
    assert moved[1].tolist() == pytest.approx([0.3 + s, 0.1], abs=1e-12)
    assert math.dist(moved[0], moved[1]) == pytest.approx(0.8, abs=1e-12)

    moved = safe_distance_shift(positions, np.array([True, False]), 0.8)
    assert moved[0].tolist() == pytest.approx([-s, 0.0], abs=1e-12)
    assert moved[1].tolist() == [0.3, 0.1]
    assert math.dist(moved[0], moved[1]) == pytest.approx(0.8, abs=1e-12)


def test_neither_vehicle_movable_leaves_both_in_place():
    positions = np.array([[0.0, 0.0], [0.3, 0.1]])
    moved = safe_distance_shift(positions, np.array([False, False]), 0.8)
    assert moved.tolist() == positions.tolist()


def test_pairs_farther_than_safe_are_untouched():
    positions = np.array([[0.0, 0.0], [0.9, 0.0], [0.0, -0.81], [5.0, 5.0], [5.6, 5.6]])
    moved = safe_distance_shift(positions, np.ones(5, dtype=bool), 0.8)
    # every pair is at least 0.81 apart (0.6*sqrt(2) = 0.849 for the last pair)
    assert moved.tolist() == positions.tolist()


def test_only_the_close_pair_of_a_troop_moves():
    positions = np.array([[0.0, 0.0], [0.3, 0.1], [3.0, 3.0], [-4.0, 2.0]])
    moved = safe_distance_shift(positions, np.ones(4, dtype=bool), 0.8)
    assert moved[2:].tolist() == positions[2:].tolist()
    assert math.dist(moved[0], moved[1]) == pytest.approx(0.8, abs=1e-12)


def test_two_separate_close_pairs_are_fixed_in_one_call():
    positions = np.array([[0.0, 0.0], [10.0, 10.0], [0.3, 0.1], [10.0, 10.5]])
    moved = safe_distance_shift(positions, np.ones(4, dtype=bool), 0.8)
    s_x = math.sqrt(0.63) - 0.3
    s_y = 0.8 - 0.5  # minor separation 0: s = 0.8 - 0.5 along y
    assert moved[0].tolist() == pytest.approx([-s_x / 2, 0.0], abs=1e-12)
    assert moved[2].tolist() == pytest.approx([0.3 + s_x / 2, 0.1], abs=1e-12)
    assert moved[1].tolist() == pytest.approx([10.0, 10.0 - s_y / 2], abs=1e-12)
    assert moved[3].tolist() == pytest.approx([10.0, 10.5 + s_y / 2], abs=1e-12)


def test_coincident_vehicles_separate_along_x_higher_index_to_plus_x():
    positions = np.array([[2.0, 2.0], [2.0, 2.0]])
    moved = safe_distance_shift(positions, BOTH, 0.8)
    assert moved[0].tolist() == pytest.approx([1.6, 2.0], abs=1e-12)
    assert moved[1].tolist() == pytest.approx([2.4, 2.0], abs=1e-12)


def test_coincident_vehicles_one_fixed():
    positions = np.array([[2.0, 2.0], [2.0, 2.0]])
    moved = safe_distance_shift(positions, np.array([True, False]), 0.8)
    assert moved[0].tolist() == pytest.approx([1.2, 2.0], abs=1e-12)
    assert moved[1].tolist() == [2.0, 2.0]


@pytest.mark.parametrize("safe", [0.0, -1.0])
def test_no_safe_distance_means_no_shift(safe):
    positions = np.array([[0.0, 0.0], [0.0, 0.0], [0.1, 0.0]])
    moved = safe_distance_shift(positions, np.ones(3, dtype=bool), safe)
    assert moved.tolist() == positions.tolist()


def test_a_single_vehicle_is_never_shifted():
    positions = np.array([[1.0, 2.0]])
    assert safe_distance_shift(positions, np.array([True]), 0.8).tolist() == [[1.0, 2.0]]
