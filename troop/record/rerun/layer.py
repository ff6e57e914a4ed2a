"""Parts of the recording that exist only while their option is on: moving obstacles
(`scenario.obstacles.motion`), the sensing range (`sensing.range`) and what the troop knows
(`sensing` other than `full`). Without them the recording is what it was before they existed.

A layer logs its static content at the start, keeps what it needs of every step, and sends it
as columns with the recorder's blocks (`positions` (s, m, D) float32 of the block's s steps).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
import rerun as rr

from troop.core.state import StepRecord

Send = Callable[[str, np.ndarray, list[rr.ComponentColumn]], None]  # entity, steps, columns


class Layer(Protocol):
    def start(self, stream: rr.RecordingStream) -> None:
        """Log the static content (styles, transforms)."""

    def keep(self, step: StepRecord) -> int:
        """Take pose k; may send what cannot wait for the block (a map image). -> the bytes it
        holds of it until the block is sent (they count toward the block's size)."""

    def send_block(self, steps: np.ndarray, positions: np.ndarray) -> None:
        """Send what was kept for these steps, then forget it."""
