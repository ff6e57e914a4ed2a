"""The sensing range (`sensing.range`) in run.rrd.

  /world/sensing/range         each vehicle's sensing circle (radius sensing.range) at step k
  /world/sensing/in_range      M_l of eq. (13): a segment from each vehicle to every obstacle
                               whose centre is within its range at step k (the true centre)

Columns per block: positions (s, m, 2), M_l (s, m, n), true centres (s, n, 2).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from troop.core.state import StepRecord
from troop.record.recorder import RunHeader
from troop.record.rerun.arrow import column, segment_strips
from troop.record.rerun.layer import Send
from troop.record.rerun.style import SMALL_TROOP, group_colours

IN_RANGE_COLOUR = (0, 220, 255)  # cyan: what a vehicle senses now


class RangeLayer:
    """The circles each vehicle senses within, and its M_l, per step."""

    def __init__(self, header: RunHeader, send: Send) -> None:
        self.header, self.send = header, send
        self.in_range: list[np.ndarray] = []  # (m, n) bool M_l per kept step
        self.centres: list[np.ndarray] = []  # (n, 2) true centres per kept step

    def start(self, stream: rr.RecordingStream) -> None:
        s = self.header.scenario
        radius = self.header.sensing.range
        assert radius is not None  # a layer of runs with a sensing range
        small = s.n_vehicles <= SMALL_TROOP
        stream.log(
            "/world/sensing/range",
            rr.Ellipses2D.from_fields(
                half_sizes=np.full((s.n_vehicles, 2), radius),  # the instances: one per vehicle
                colors=group_colours(s.vehicle_group, shade=0.8 if small else 0.4),
                line_radii=-0.75 if small else -0.5,
                draw_order=25.0,
            ),
            static=True,
        )
        stream.log(
            "/world/sensing/in_range",
            rr.LineStrips2D.from_fields(colors=IN_RANGE_COLOUR, radii=-1.0, draw_order=28.0),
            static=True,
        )

    def keep(self, step: StepRecord) -> int:
        assert step.perception is not None and step.perception.in_range is not None
        assert step.obstacles is not None
        self.in_range.append(step.perception.in_range.copy())
        self.centres.append(step.obstacles.centres.copy())
        return self.in_range[-1].nbytes + self.centres[-1].nbytes

    def send_block(self, steps: np.ndarray, positions: np.ndarray) -> None:
        in_range, centres = np.stack(self.in_range), np.stack(self.centres)
        self.in_range, self.centres = [], []
        s, m = positions.shape[:2]
        circles = rr.Ellipses2D.columns(centers=positions.reshape(-1, 2))
        self.send("/world/sensing/range", steps, list(circles.partition(np.full(s, m))))
        row, vehicle, obstacle = np.nonzero(in_range)  # sorted by step: the rows' order
        segments = np.stack([positions[row, vehicle], centres[row, obstacle]], axis=1)
        lengths = np.bincount(row, minlength=s)
        strips = column(rr.LineStrips2D.descriptor_strips(), segment_strips(segments), lengths)
        self.send("/world/sensing/in_range", steps, [strips])
