"""Colour scales that say what they are: a non-linear or clipped mapping of values to colours
names itself on its colour bar ("M$_p$ (cost, log scale, clipped below 0.00076)").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colorbar import Colorbar
from matplotlib.colors import LogNorm, Normalize, PowerNorm
from matplotlib.figure import Figure


@dataclass(frozen=True)
class ColourScale:
    """How a colour bar maps values to colours, and what its label says of that mapping."""

    norm: Normalize | None = None  # None: linear over the values' range
    note: str = ""  # e.g. "log scale, clipped below 0.00076"; empty for a linear scale
    extend: Literal["neither", "min", "max"] = "neither"  # the clipped end, drawn as an arrow

    def labelled(self, label: str) -> str:
        """`label` with the note inside its parentheses: "M$_p$ (cost, log scale, ...)"."""
        if not self.note:
            return label
        if label.endswith(")"):
            return f"{label[:-1]}, {self.note})"
        return f"{label} ({self.note})"


LINEAR = ColourScale()


def log_scale(values: np.ndarray, floor: float) -> ColourScale:
    """Logarithmic from `floor` times the largest value up to it; smaller values (zeros too) take
    the floor's colour. Linear when no value is positive."""
    top = float(values.max()) if values.size else 0.0
    if top <= 0:
        return LINEAR
    low = floor * top
    return ColourScale(LogNorm(low, top, clip=True), f"log scale, clipped below {low:.2g}", "min")


def power_scale(values: np.ndarray, gamma: float, percentile: float) -> ColourScale:
    """(v / top)^gamma from 0 up to the values' `percentile`-th percentile (top); larger values
    take the top's colour."""
    top = float(np.percentile(values, percentile)) or 1.0
    note = f"power {gamma:g} scale, clipped above {top:.2g}, the {percentile:g}th percentile"
    return ColourScale(PowerNorm(gamma, vmin=0.0, vmax=top), note, "max")


def colour_bar(
    fig: Figure,
    mappable: ScalarMappable,
    ax: Axes | list[Axes],
    label: str,
    scale: ColourScale = LINEAR,
    **style: Any,
) -> Colorbar:
    """The colour bar of `mappable`, its label saying the scale when it is not linear."""
    return fig.colorbar(mappable, ax=ax, label=scale.labelled(label), extend=scale.extend, **style)
