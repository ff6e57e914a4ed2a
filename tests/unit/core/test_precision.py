"""planner.precision=float32: the goal and obstacle terms in single precision stay within their
stated bounds of float64 (troop.core.planners.contour.goal_cost, troop.core.peaks), on cases
whose values can be checked by hand, and the option is left out of the logged config when off;
the peaks' blocks and chunks change no bit of their sum."""

from __future__ import annotations

import math
from unittest import mock

import numpy as np
import pytest

from troop.config.schema import GoalCost, ObstacleCombine, without_options_off
from troop.core import peaks as peaks_module
from troop.core.peaks import peaks_on_contour
from troop.core.planners.contour import goal_cost
from troop.core.space import contour_directions

DIRECTIONS = contour_directions(72)


def test_goal_distance_in_float32_within_its_bound() -> None:
    """A vehicle at (300, 400), its goal at the origin, r = 1: at theta = 0 the contour point is
    (301, 400), g = sqrt(250601) = 500.6006...; every direction within
    2^-23 (||d|| + r)^2 / g + 2^-24 g of float64 (about 9e-5 here)."""
    position, goal = np.array([[300.0, 400.0]]), np.zeros((1, 2))
    exact = goal_cost(position, DIRECTIONS, 1.0, goal, GoalCost.distance)
    single = goal_cost(position, DIRECTIONS, 1.0, goal, GoalCost.distance, dtype=np.float32)
    assert single.dtype == np.float32
    assert exact[0, 0] == math.sqrt(250601.0)
    bound = 2.0**-23 * 501.0**2 / exact + 2.0**-24 * exact
    assert np.all(np.abs(single - exact) <= bound)
    assert np.abs(single - exact).max() > 0  # float32 indeed


def test_a_peak_in_float32_within_its_bound() -> None:
    """One obstacle peak (c = 1, v = 0.5) at (1.5, 0), the vehicle at the origin, r = 1: at
    theta = 0 the point (1, 0) is 0.5 from it, exp(-1); at theta = pi, 2.5: exp(-25). With
    d = p - x_s = (-1.5, 0) the exponent is z = a_x u_x + a_y u_y + a_1 with a_x = -2 r d_x / v^2
    = 12, a_y = 0, a_1 = -(||d||^2 + r^2) / v^2 = -13: each value within
    (|a_x| + |a_y| + |a_1| + 1) 2^-22 = 26 * 2^-22 of float64, relatively."""
    args = (np.zeros((1, 2)), DIRECTIONS, 1.0, np.array([0]), np.array([[1.5, 0.0]]))
    peak = (np.array([0.5]), np.array([1.0]), ObstacleCombine.sum)
    exact = peaks_on_contour(*args, *peak)
    single = peaks_on_contour(*args, *peak, np.float32)
    assert exact[0, 0] == math.exp(-1.0) and exact[0, 36] == math.exp(-25.0)
    assert np.all(np.abs(single[0] - exact[0]) <= 26 * 2.0**-22 * exact[0])
    assert np.abs(single - exact).max() > 0  # float32 indeed


def test_precision_float64_is_left_out_of_the_logged_config() -> None:
    planner = {"n_directions": 72, "precision": "float64"}
    assert without_options_off({"planner": planner}) == {"planner": {"n_directions": 72}}
    single = {"n_directions": 72, "precision": "float32"}
    assert without_options_off({"planner": single}) == {"planner": single}


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_peaks_summed_over_many_blocks_and_chunks_add_each_vehicles_peaks_in_order(
    dtype: type,
) -> None:
    """With blocks of 24 values (3 rows at N = 8) and chunks of 2 blocks, 120 peaks of 30
    vehicles (some with none, every one with two or more so no block is a single row) give the
    bits of one exponent product for all peaks and a sequential sum per vehicle."""
    rng = np.random.default_rng(3)
    directions = contour_directions(8)
    owner = np.sort(rng.choice(np.arange(0, 60, 2), 60)).repeat(2)  # vehicles 0..58, even
    centres = rng.uniform(-3, 3, (60, 2))
    peaks = rng.uniform(-3, 3, (len(owner), 2))
    widths, weights = rng.uniform(0.5, 2.0, len(owner)), rng.uniform(0.5, 2.0, len(owner))
    with (
        mock.patch.object(peaks_module, "BLOCK_VALUES", 24),
        mock.patch.object(peaks_module, "CHUNK_VALUES", 48),
    ):
        got = peaks_on_contour(
            centres, directions, 1.0, owner, peaks, widths, weights, ObstacleCombine.sum, dtype
        )
    d = centres[owner] - peaks
    inv_v2 = 1.0 / widths**2  # the coefficients as troop.core.peaks rounds them
    offset = np.log(weights) - (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + 1.0) * inv_v2
    affine = np.column_stack([d * (-2.0 * inv_v2)[:, None], offset]).astype(dtype)
    values = np.exp(affine @ np.vstack([directions.T, np.ones(8)]).astype(dtype))
    expected = np.zeros((60, 8), dtype)
    for k, vehicle in enumerate(owner):  # in order, peak after peak
        expected[vehicle] += values[k]
    assert np.array_equal(got, expected)
