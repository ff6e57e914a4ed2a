"""Moving obstacles (`scenario.obstacles.motion` other than static) in run.rrd.

  /world/obstacles             true centres at step k (labels c_i, v_i); /width and /core circles
  /world/obstacles/trails      one segment per obstacle per step (drawn up to the cursor)
  /world/map                   M_p of the true obstacles, re-drawn as they move (`maps`)

Instead of the static obstacles and map (`static.log_world` leaves them out): static data would
hide the temporal. Centres (s, n, 2) per block.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from troop.core.state import StepRecord
from troop.record.recorder import RunHeader
from troop.record.rerun.arrow import trail_column
from troop.record.rerun.layer import Send
from troop.record.rerun.maps import MapImages
from troop.record.rerun.static import obstacle_labels, obstacle_rings

TRAIL_COLOUR = (255, 255, 255)


class MovingLayer:
    """The obstacles' centres, circles and trails per step, and the true map as it changes."""

    def __init__(self, header: RunHeader, send: Send) -> None:
        self.header, self.send = header, send
        self.map = MapImages("/world/map", header, send)
        self.centres: list[np.ndarray] = []  # (n, 2) per kept step
        self.previous: np.ndarray | None = None  # (n, 2) at the last step sent

    def start(self, stream: rr.RecordingStream) -> None:
        o = self.header.scenario.world.obstacles
        self.map.start(stream)
        stream.log(
            "/world/obstacles",
            rr.Points2D.from_fields(radii=-2.0, colors=(255, 255, 255), labels=obstacle_labels(o)),
            static=True,
        )
        for name, half_sizes, colour in obstacle_rings(o, self.header.scenario.core_radius):
            stream.log(
                f"/world/obstacles/{name}",
                rr.Ellipses2D.from_fields(half_sizes=half_sizes, colors=colour, line_radii=-1.0),
                static=True,
            )
        stream.log(
            "/world/obstacles/trails",
            rr.LineStrips2D.from_fields(colors=TRAIL_COLOUR, radii=-0.5, draw_order=29.0),
            static=True,
        )

    def keep(self, step: StepRecord) -> None:
        assert step.obstacles is not None  # the loop hands out every step's obstacles
        self.centres.append(step.obstacles.centres.copy())
        self.map.show(step.step, step.obstacles, np.ones(len(step.obstacles), dtype=bool))

    def send_block(self, steps: np.ndarray, positions: np.ndarray) -> None:
        centres = np.stack(self.centres).astype(np.float32)  # (s, n, 2)
        self.centres = []
        s, n = centres.shape[:2]
        flat, lengths = centres.reshape(-1, 2), np.full(s, n)
        points = rr.Points2D.columns(positions=flat).partition(lengths)
        self.send("/world/obstacles", steps, list(points))
        circles = list(rr.Ellipses2D.columns(centers=flat).partition(lengths))
        for name in ("width", "core"):  # the same centres; their half sizes are static
            self.send(f"/world/obstacles/{name}", steps, circles)
        self.send_trails(steps, centres)
        self.previous = centres[-1]

    def send_trails(self, steps: np.ndarray, centres: np.ndarray) -> None:
        """At step k one segment per obstacle from its centre at k-1 to k (none at k = 0)."""
        trails = trail_column(self.previous, steps, centres)
        if trails is not None:
            self.send("/world/obstacles/trails", trails[0], [trails[1]])
