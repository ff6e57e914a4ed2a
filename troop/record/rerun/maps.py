"""Obstacle maps M_p (eq. 12) that change during a run, as depth images on the step timeline.

An image is logged at step 0 and again only when what it shows changes: a peak appears or
disappears, or a peak it shows has moved more than DRIFT of its width v_i since it was drawn
(moving obstacles, refined estimates). Its format, colours and placement are logged once, as
the static /world/map's are; each image is sent as soon as it is drawn (one image of
map_cells^2 floats at a time, never a block of them).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from troop.core.world import Obstacles
from troop.record.recorder import RunHeader
from troop.record.rerun.layer import Send
from troop.record.rerun.style import MAP_COLORMAP

DRIFT = 0.25  # a peak that has moved this many widths since the last image is drawn again


class MapImages:
    """M_p of the obstacles shown at each step, on the header's grid, drawn when it changes."""

    def __init__(self, entity: str, header: RunHeader, send: Send) -> None:
        self.entity, self.header, self.send = entity, header, send
        self.shown: np.ndarray | None = None  # (n,) bool: the peaks of the last image
        self.centres = np.zeros((0, 2))  # (n, D) their centres then (none before the first)

    def start(self, stream: rr.RecordingStream) -> None:
        """The image's format, colour map and range (the true map's), and its pixels-to-world
        transform, as static."""
        grid = self.header.obstacle_map
        rows, cols = grid.values.shape
        top = max(float(grid.values.max()), 1e-6)  # the colours of the true map at step 0
        image_format = rr.components.ImageFormat(width=cols, height=rows, channel_datatype="F32")
        stream.log(
            self.entity,
            rr.DepthImage.from_fields(
                format=image_format,
                meter=1.0,
                colormap=MAP_COLORMAP,
                depth_range=[0.0, top],
                draw_order=-10.0,
            ),
            rr.Transform3D(translation=[*grid.lower, 0.0], scale=[*grid.cell_size, 1.0]),
            static=True,
        )

    def show(self, k: int, obstacles: Obstacles, shown: np.ndarray) -> None:
        """At step k, the `shown` (n,) of these obstacles: drawn and sent if they changed."""
        if not self.changed(obstacles, shown):
            return
        self.shown, self.centres = shown.copy(), obstacles.centres.copy()
        field = self.header.field_of(
            Obstacles(obstacles.centres[shown], obstacles.weights[shown], obstacles.widths[shown])
        )
        buffer = np.ascontiguousarray(field, dtype=np.float32).view(np.uint8).reshape(1, -1)
        self.send(self.entity, np.array([k]), list(rr.DepthImage.columns(buffer=buffer)))

    def changed(self, obstacles: Obstacles, shown: np.ndarray) -> bool:
        if self.shown is None or not np.array_equal(shown, self.shown):
            return True
        moved = np.linalg.norm(obstacles.centres - self.centres, axis=-1)
        return bool(np.any(shown & (moved > DRIFT * obstacles.widths)))
