"""A terminal line that follows the run: step, arrivals (only when stderr is a terminal)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

from troop.recorder import RunOutcome, StepRecord


class ProgressLine:
    """Rewrites one line on `stream` at most every `interval` seconds; ends it at close."""

    def __init__(self, max_steps: int, stream: TextIO = sys.stderr, interval: float = 0.2) -> None:
        self.max_steps, self.stream, self.interval = max_steps, stream, interval
        self.shown = 0.0

    def record(self, step: StepRecord) -> None:
        now = time.monotonic()
        if now - self.shown >= self.interval:
            self.shown = now
            arrived = int(step.arrived.sum())
            self.stream.write(
                f"\rstep {step.step}/{self.max_steps}, {arrived}/{len(step.arrived)} arrived"
            )
            self.stream.flush()

    def close(self, outcome: RunOutcome) -> None:
        if self.shown:
            self.stream.write("\r\033[K")  # clear the line: the summary follows
            self.stream.flush()
