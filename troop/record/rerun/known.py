"""What the troop knows of the obstacles (`sensing` other than `full`) in run.rrd: the map it
plans with, beside the true one.

  /known                       flips y, as /world does: the space of the "known" map view
  /known/map                   M_p (eq. 12) of the obstacles known to any vehicle at the troop's
                               estimates: logged at step 0 and again only when the known set
                               changes (or a shown estimate moved, `maps.DRIFT`)
  /known/obstacles             the known obstacles' estimated centres at step k, cyan while some
                               vehicle senses them (M_l), white when only remembered; /width
                               circles of their (widened) widths v'

The troop's view is the union over its vehicles: obstacle j is known when some vehicle knows it,
at the mean of the estimates of the vehicles that know it (one estimate with memory shared).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from troop.core.sensing import KnownObstacles
from troop.core.state import StepRecord
from troop.core.world import Obstacles
from troop.record.recorder import RunHeader
from troop.record.rerun.layer import Send
from troop.record.rerun.maps import MapImages
from troop.record.rerun.sensing import IN_RANGE_COLOUR

REMEMBERED_COLOUR = (255, 255, 255)


def troop_view(known: KnownObstacles) -> tuple[np.ndarray, Obstacles]:
    """The obstacles known to any of the m vehicles -> known (n,) bool, and the obstacles at the
    troop's estimates: centres (n, D), widths (n,) (unused where nobody knows one)."""
    n = len(known.weights)
    knows = np.ones((1, n), dtype=bool) if known.known is None else known.known  # (m or 1, n)
    centres, widths = known.centres, known.widths
    if centres.ndim == 3:  # (m, n, D): each vehicle's estimates
        centres = per_vehicle_mean(centres, knows[..., None])
    if widths.ndim == 2:  # (m, n)
        widths = per_vehicle_mean(widths, knows)
    return np.any(knows, axis=0), Obstacles(centres, known.weights, widths)


def per_vehicle_mean(values: np.ndarray, knows: np.ndarray) -> np.ndarray:
    """(m, n, ...) values -> (n, ...) their mean over the vehicles that know each obstacle (0
    where none does)."""
    weights = np.broadcast_to(knows, values.shape).astype(float)
    return (weights * values).sum(axis=0) / np.maximum(weights.sum(axis=0), 1.0)


class KnownLayer:
    """The known map, and the known obstacles' estimates per step."""

    def __init__(self, header: RunHeader, send: Send) -> None:
        self.send = send
        self.map = MapImages("/known/map", header, send)
        self.centres: list[np.ndarray] = []  # per kept step: the known obstacles' (k, 2)
        self.widths: list[np.ndarray] = []  # their (k,) widths
        self.sensed: list[np.ndarray] = []  # (k,) bool: in some vehicle's range now

    def start(self, stream: rr.RecordingStream) -> None:
        stream.log("/known", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
        self.map.start(stream)
        stream.log("/known/obstacles", rr.Points2D.from_fields(radii=-2.0), static=True)
        stream.log(
            "/known/obstacles/width",
            rr.Ellipses2D.from_fields(colors=(180, 180, 180), line_radii=-1.0),
            static=True,
        )

    def keep(self, step: StepRecord) -> int:
        assert step.perception is not None  # the loop hands out every step's perception
        known, obstacles = troop_view(step.perception.obstacles)
        self.map.show(step.step, obstacles, known)
        in_range = step.perception.in_range
        sensed = known if in_range is None else np.any(in_range, axis=0)
        self.centres.append(obstacles.centres[known])
        self.widths.append(obstacles.widths[known])
        self.sensed.append(sensed[known])
        return self.centres[-1].nbytes + self.widths[-1].nbytes + self.sensed[-1].nbytes

    def send_block(self, steps: np.ndarray, positions: np.ndarray) -> None:
        lengths = np.array([len(w) for w in self.widths])
        centres = np.concatenate(self.centres).astype(np.float32)
        widths, sensed = np.concatenate(self.widths), np.concatenate(self.sensed)
        self.centres, self.widths, self.sensed = [], [], []
        colours = np.where(sensed[:, None], IN_RANGE_COLOUR, REMEMBERED_COLOUR).astype(np.uint8)
        points = rr.Points2D.columns(positions=centres, colors=colours)
        self.send("/known/obstacles", steps, list(points.partition(lengths)))
        half_sizes = np.repeat(widths[:, None], 2, axis=1)
        circles = rr.Ellipses2D.columns(centers=centres, half_sizes=half_sizes)
        self.send("/known/obstacles/width", steps, list(circles.partition(lengths)))
