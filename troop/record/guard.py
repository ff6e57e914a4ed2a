"""Writes that Ctrl-C cannot cut in half."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from troop.recorder import Recorder, RunOutcome, StepRecord


@contextmanager
def interrupts_held() -> Iterator[None]:
    """Hold Ctrl-C until the block ends, then deliver it as usual: a write is never cut in half.

    mcap's Writer is not safe against a KeyboardInterrupt inside add_message: a chunk being
    finished is lost while the file's statistics still count its messages.
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers belong to the main thread
        return
    pending: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
        if pending:
            signal.raise_signal(signal.SIGINT)


class HeldInterrupts:
    """Feeds `recorder` with Ctrl-C held during each call (see `interrupts_held`)."""

    def __init__(self, recorder: Recorder) -> None:
        self.recorder = recorder

    def record(self, step: StepRecord) -> None:
        with interrupts_held():
            self.recorder.record(step)

    def close(self, outcome: RunOutcome) -> None:
        with interrupts_held():
            self.recorder.close(outcome)
