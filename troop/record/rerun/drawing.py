"""The spatial views a run is drawn in, and the one code path that draws into any of them.

A run in the plane is drawn once, under /world (a 2-D view). An aerial run (scenario.dimensions
3, `troop.core.space`) is drawn twice from the same columns: under /space in 3-D (Points3D,
Ellipsoids3D, LineStrips3D, Arrows3D) and under /world as its top view, the x-y projection
drawn exactly as a run in the plane is (points[..., :2], the obstacles' circles at their x-y,
and the map M_p: in 3-D the horizontal slice at z = `ObstacleMap.height`).

Every spatial entity is logged once per drawing, `drawing.entity(name)`, with that drawing's
archetypes and points `drawing.at(points)`: (..., D) -> (..., dims).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import rerun as rr

from troop.record.recorder import RunHeader


@dataclass(frozen=True)
class Drawing:
    """One spatial view's entities: under `root`, points of `dims` coordinates, drawn with the
    archetypes of that dimension (Rerun has a 2-D and a 3-D family of each)."""

    root: str  # "/world" (the plane, or the top view of a 3-D run) or "/space" (3-D)
    dims: int  # 2 or 3: how many coordinates of a point it draws
    frame: rr.AsComponents  # static at the root: y flipped (2-D views draw y down), or z up
    points: type[rr.Points2D] | type[rr.Points3D]
    arrows: type[rr.Arrows2D] | type[rr.Arrows3D]
    strips: type[rr.LineStrips2D] | type[rr.LineStrips3D]
    rings: type[rr.Ellipses2D] | type[rr.Ellipsoids3D]  # circles, or spheres
    boxes: type[rr.Boxes2D] | type[rr.Boxes3D]
    # what a 3-D view draws otherwise (Boxes2D are outlines, Ellipses2D rings, labels cheap):
    filled: dict[str, Any] = field(default_factory=dict)  # obstacles' spheres: solid
    outlined: dict[str, Any] = field(default_factory=dict)  # the bounds: a wireframe box
    quiet: dict[str, Any] = field(default_factory=dict)  # obstacles' labels: on hover only

    def entity(self, name: str) -> str:
        """`name` under this drawing's root: entity("vehicles") -> "/world/vehicles"."""
        return f"{self.root}/{name}"

    def at(self, points: np.ndarray) -> np.ndarray:
        """(..., D) points or vectors -> (..., dims): as they are, or their x-y projection."""
        return points[..., : self.dims]

    def order(self, draw_order: float) -> dict[str, Any]:
        """A 2-D archetype's draw order (the 3-D ones have none: depth orders them)."""
        return {"draw_order": draw_order} if self.dims == 2 else {}


PLANE = Drawing(
    "/world",
    2,
    rr.Transform3D(scale=[1.0, -1.0, 1.0]),
    rr.Points2D,
    rr.Arrows2D,
    rr.LineStrips2D,
    rr.Ellipses2D,
    rr.Boxes2D,
)
SPACE = Drawing(
    "/space",
    3,
    rr.ViewCoordinates.RIGHT_HAND_Z_UP,
    rr.Points3D,
    rr.Arrows3D,
    rr.LineStrips3D,
    rr.Ellipsoids3D,
    rr.Boxes3D,
    filled={"fill_mode": "solid"},
    outlined={"fill_mode": "majorwireframe"},
    quiet={"show_labels": False},
)


def drawings(header: RunHeader) -> tuple[Drawing, ...]:
    """The plane's drawing; in 3-D also the 3-D one (after it: a run in the plane is logged as
    it always was, and the top view of one in 3-D the same way)."""
    return (PLANE,) if header.scenario.dims == 2 else (PLANE, SPACE)
