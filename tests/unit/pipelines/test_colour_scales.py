"""pipelines.colour_scales: a non-linear or clipped colour scale says so in its colour bar's label,
and maps values as it says."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import LogNorm, PowerNorm
from matplotlib.figure import Figure

from pipelines.colour_scales import LINEAR, colour_bar, log_scale, power_scale


def test_a_log_scale_spans_its_decades_and_draws_smaller_values_at_the_floor() -> None:
    values = np.array([[0.0, 1e-9], [0.02, 2.0]])
    scale = log_scale(values, 1e-3)
    assert isinstance(scale.norm, LogNorm)
    assert (scale.norm.vmin, scale.norm.vmax) == pytest.approx((2e-3, 2.0))
    mapped = np.asarray(scale.norm(values))
    assert mapped[0].tolist() == [0.0, 0.0]  # zero and below the floor: the floor's colour
    assert mapped[1] == pytest.approx([1 / 3, 1.0])  # 0.02: one decade above 2e-3, of three
    assert scale.extend == "min"
    assert scale.labelled("M$_p$ (cost)") == "M$_p$ (cost, log scale, clipped below 0.002)"


@pytest.mark.parametrize("values", [np.zeros((3, 3)), np.zeros((0, 0))])
def test_a_log_scale_of_nothing_positive_is_linear(values: np.ndarray) -> None:
    scale = log_scale(values, 1e-4)
    assert scale == LINEAR
    assert scale.labelled("M$_p$ (cost)") == "M$_p$ (cost)"


def test_a_power_scale_clips_above_its_percentile() -> None:
    values = np.arange(101.0)
    scale = power_scale(values, 0.5, 90)
    assert isinstance(scale.norm, PowerNorm) and scale.norm.gamma == 0.5
    assert (scale.norm.vmin, scale.norm.vmax) == (0.0, 90.0)
    assert float(scale.norm(22.5)) == pytest.approx(0.5)  # sqrt(22.5 / 90)
    assert scale.extend == "max"
    assert scale.labelled("gap") == "gap (power 0.5 scale, clipped above 90, the 90th percentile)"


def test_the_colour_bar_carries_the_scale() -> None:
    fig = Figure()
    ax = fig.add_subplot()
    values = np.linspace(0.0, 1.0, 16).reshape(4, 4)
    scale = log_scale(values, 1e-2)
    bar = colour_bar(fig, ax.imshow(values, norm=scale.norm), ax, "M$_p$ (cost)", scale)
    assert bar.ax.get_ylabel() == "M$_p$ (cost, log scale, clipped below 0.01)"
    assert bar.ax.get_yscale() == "log" and bar.extend == "min"
