"""A terminal line that follows the run: step, arrivals (only when stderr is a terminal).

It is fed like a recorder, and writes no file.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TextIO

from troop.core.state import StepRecord
from troop.record.recorder import RunHeader, RunOutcome


class ProgressLine:
    """Rewrites one line on `stream` at most every `interval` seconds; ends it at close."""

    path: Path | None = None

    def __init__(self, stream: TextIO = sys.stderr, interval: float = 0.2) -> None:
        self.stream: TextIO | None = stream
        self.interval = interval
        self.shown = 0.0
        self.max_steps = 0

    def start(self, header: RunHeader) -> None:
        self.max_steps = header.scenario.max_steps

    def record(self, step: StepRecord) -> None:
        now = time.monotonic()
        if now - self.shown >= self.interval:
            self.shown = now
            arrived = int(step.arrived.sum())
            self.show(f"\rstep {step.step}/{self.max_steps}, {arrived}/{len(step.arrived)} arrived")

    def close(self, outcome: RunOutcome) -> None:
        if self.shown:
            self.show("\r\033[K")  # clear the line: the summary follows

    def show(self, text: str) -> None:
        """Write to the terminal; once it has gone (SIGHUP: its writes fail), stay quiet."""
        if self.stream is None:
            return
        try:
            self.stream.write(text)
            self.stream.flush()
        except OSError:
            self.stream = None
