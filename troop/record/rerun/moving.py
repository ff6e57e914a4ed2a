"""Moving obstacles (`scenario.obstacles.motion` other than static) in run.rrd.

  /world/obstacles             true centres at step k (labels c_i, v_i); /width and /core circles
  /world/obstacles/trails      one segment per obstacle per step (drawn up to the cursor)
  /world/map                   M_p of the true obstacles, re-drawn as they move (`maps`; in 3-D
                               the slice at z = ObstacleMap.height)
  /space/obstacles/...         in 3-D the same in the 3-D view: /width and /core spheres, trails

Instead of the static obstacles and map (`static.log_world` leaves them out): static data would
hide the temporal. Centres (s, n, D) per block; each drawing takes its coordinates (`drawing`).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from troop.core.state import StepRecord
from troop.record.recorder import RunHeader
from troop.record.rerun.arrow import trail_column
from troop.record.rerun.drawing import Drawing, drawings
from troop.record.rerun.layer import Send
from troop.record.rerun.maps import MapImages
from troop.record.rerun.static import obstacle_labels, obstacle_rings

TRAIL_COLOUR = (255, 255, 255)


class MovingLayer:
    """The obstacles' centres, circles (spheres in 3-D) and trails per step in every drawing,
    and the true map as it changes."""

    def __init__(self, header: RunHeader, send: Send) -> None:
        self.header, self.send = header, send
        self.drawings = drawings(header)
        self.map = MapImages("/world/map", header, send)
        self.centres: list[np.ndarray] = []  # (n, D) per kept step
        self.previous: np.ndarray | None = None  # (n, D) at the last step sent

    def start(self, stream: rr.RecordingStream) -> None:
        self.map.start(stream)
        for drawing in self.drawings:
            self.log_styles(stream, drawing)

    def log_styles(self, stream: rr.RecordingStream, drawing: Drawing) -> None:
        """The labels, ring sizes and trail style of one drawing's obstacles, as static."""
        o = self.header.scenario.world.obstacles
        stream.log(
            drawing.entity("obstacles"),
            drawing.points.from_fields(
                radii=-2.0, colors=(255, 255, 255), labels=obstacle_labels(o), **drawing.quiet
            ),
            static=True,
        )
        for name, half_sizes, style in obstacle_rings(o, self.header.scenario.core_radius, drawing):
            stream.log(
                drawing.entity(f"obstacles/{name}"),
                drawing.rings.from_fields(half_sizes=half_sizes, line_radii=-1.0, **style),
                static=True,
            )
        stream.log(
            drawing.entity("obstacles/trails"),
            drawing.strips.from_fields(colors=TRAIL_COLOUR, radii=-0.5, **drawing.order(29.0)),
            static=True,
        )

    def keep(self, step: StepRecord) -> int:
        assert step.obstacles is not None  # the loop hands out every step's obstacles
        self.centres.append(step.obstacles.centres.copy())
        self.map.show(step.step, step.obstacles, np.ones(len(step.obstacles), dtype=bool))
        return self.centres[-1].nbytes

    def send_block(self, steps: np.ndarray, positions: np.ndarray) -> None:
        centres = np.stack(self.centres).astype(np.float32)  # (s, n, D)
        self.centres = []
        for drawing in self.drawings:
            self.send_centres(drawing, steps, drawing.at(centres))
        self.previous = centres[-1]

    def send_centres(self, drawing: Drawing, steps: np.ndarray, centres: np.ndarray) -> None:
        """The centres (s, n, dims) of one drawing: points, rings and trails."""
        s, n = centres.shape[:2]
        flat, lengths = centres.reshape(-1, drawing.dims), np.full(s, n)
        points = drawing.points.columns(positions=flat).partition(lengths)
        self.send(drawing.entity("obstacles"), steps, list(points))
        rings = list(drawing.rings.columns(centers=flat).partition(lengths))
        for name in ("width", "core"):  # the same centres; their half sizes are static
            self.send(drawing.entity(f"obstacles/{name}"), steps, rings)
        self.send_trails(drawing, steps, centres)

    def send_trails(self, drawing: Drawing, steps: np.ndarray, centres: np.ndarray) -> None:
        """At step k one segment per obstacle from its centre at k-1 to k (none at k = 0)."""
        previous = None if self.previous is None else drawing.at(self.previous)
        trails = trail_column(previous, steps, centres)
        if trails is not None:
            self.send(drawing.entity("obstacles/trails"), trails[0], [trails[1]])
