"""Every signal handler of troop, in one place.

- While the command starts (imports, Hydra's composition) Ctrl-C ends it quietly: nothing has
  been written yet (`quiet_until_started`).
- Once a run or a sweep has started, Ctrl-C is Python's KeyboardInterrupt again (`started`): the
  run's recorders are closed as incomplete on the way out (`troop.app.lifecycle`).
- During a recorder's write Ctrl-C is held and delivered after it (`interrupts_held`): a write
  is never cut in half.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

STARTING_MESSAGE = "troop: error: interrupted before the run started; no run.mcap written"


def interrupted_while_starting(signum: int, frame: FrameType | None) -> None:
    """Ctrl-C during the imports or Hydra's composition: nothing to finish, so no traceback."""
    print(STARTING_MESSAGE, file=sys.stderr)
    raise SystemExit(130)


def quiet_until_started() -> None:
    """Ctrl-C ends the command with one line until `started` is called (the CLI only)."""
    signal.signal(signal.SIGINT, interrupted_while_starting)


def started() -> None:
    """From now on Ctrl-C raises KeyboardInterrupt, which finishes what was opened."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)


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
