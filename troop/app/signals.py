"""Every signal handler of troop, in one place.

Three signals end a run: SIGINT (Ctrl-C), SIGTERM (what `timeout`, Slurm, Kubernetes and Ray
send) and SIGHUP (the terminal went away). All three are handled alike:

- While the command starts (imports, Hydra's composition) a signal ends it with one line and
  status 128 + its number: nothing has been written yet (`quiet_until_started`).
- Once a run or a sweep has started (`started`), SIGINT is Python's KeyboardInterrupt and SIGTERM
  or SIGHUP raise `Interrupted`, a KeyboardInterrupt too: the run's recorders are closed as
  incomplete on the way out (`troop.app.lifecycle`), the log's reason naming the signal
  (`reason`: "KeyboardInterrupt" for SIGINT, else "SIGTERM" or "SIGHUP"), and the command exits
  with 128 + the signal's number (`exit_status`: 130, 143, 129).
- A process with worker processes (a joblib sweep's) passes the signal on to them and waits for
  them to finish their files before it stops itself; a worker whose job was interrupted exits
  (`end_worker`), one that is between jobs dies of the signal as it would have anyway.
- During a recorder's write the three are held and delivered after it (`interrupts_held`): a
  write is never cut in half.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from types import FrameType
from typing import Any, NoReturn

HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
WORKERS_SECONDS = 20.0  # how long a sweep waits for its workers to finish their files
STARTING_MESSAGE = "troop: error: interrupted before the run started; no run.mcap written"


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl-C raises KeyboardInterrupt: finished the same way."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def signal_number(error: BaseException) -> int:
    """The signal behind an interrupt: SIGINT for a plain KeyboardInterrupt."""
    return error.signum if isinstance(error, Interrupted) else int(signal.SIGINT)


def reason(error: BaseException) -> str:
    """What stopped a run, as its log says: the signal's name, the exception's otherwise
    ("KeyboardInterrupt" for Ctrl-C, as it always was)."""
    if isinstance(error, Interrupted):
        return signal.Signals(error.signum).name
    return type(error).__name__


def exit_status(error: BaseException) -> int:
    """128 + the signal's number, as a shell reports a process its signal ended."""
    return 128 + signal_number(error)


def named(error: BaseException) -> str:
    """' (SIGTERM)' for a signal other than Ctrl-C, '' for Ctrl-C: for the one-line messages."""
    return f" ({reason(error)})" if isinstance(error, Interrupted) else ""


def on_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def interrupted_while_starting(signum: int, frame: FrameType | None) -> None:
    """A signal during the imports or Hydra's composition: nothing to finish, so no traceback."""
    message = STARTING_MESSAGE
    if signum != signal.SIGINT:
        name = signal.Signals(signum).name
        message = message.replace("started;", f"started ({name});")
    print(message, file=sys.stderr)
    raise SystemExit(128 + signum)


def quiet_until_started() -> None:
    """A signal ends the command with one line until `started` is called (the CLI only)."""
    for signum in HANDLED:
        signal.signal(signum, interrupted_while_starting)


def stop(signum: int, frame: FrameType | None) -> None:
    """The handler once a run or a sweep has started: pass the signal on, then raise."""
    pass_on(signum)
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Interrupted(signum)


def started() -> None:
    """From now on a signal raises KeyboardInterrupt (or Interrupted), which finishes what was
    opened."""
    if on_main_thread():
        for signum in HANDLED:
            signal.signal(signum, stop)


def pass_on(signum: int, timeout: float = WORKERS_SECONDS) -> None:
    """Send `signum` to this process's worker processes and wait (up to `timeout`) until they
    have ended: a worker in a job finishes its files first (a pool that is torn down after
    this kills its workers, and a killed worker's run.mcap would be cut short)."""
    workers = multiprocessing.active_children()
    for worker in workers:
        if worker.pid is not None:
            with suppress(ProcessLookupError):
                os.kill(worker.pid, signum)
    deadline = time.monotonic() + timeout
    for worker in workers:
        worker.join(max(0.0, deadline - time.monotonic()))


def in_worker() -> bool:
    """Whether this is a worker process of a local pool (joblib's loky workers)."""
    return multiprocessing.parent_process() is not None


@contextmanager
def ignored() -> Iterator[None]:
    """Ignore the three while the command reports an interrupt it is already stopping for (the
    same Ctrl-C reaches a worker from the terminal and from its sweep)."""
    if not on_main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, signal.SIG_IGN) for signum in HANDLED}
    try:
        yield
    finally:
        restore(previous)


def restore(previous: dict[signal.Signals, Any]) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, signal.SIG_DFL if handler is None else handler)


def end_job() -> None:
    """After a sweep job in a worker process: between jobs a signal ends the worker as it did
    before troop's handlers (its sweep is stopping)."""
    if on_main_thread() and in_worker():
        for signum in HANDLED:
            signal.signal(signum, signal.SIG_DFL)


def end_worker(message: str, code: int) -> NoReturn:
    """A worker whose job was interrupted: say so and exit, its sweep is stopping."""
    for signum in HANDLED:
        signal.signal(signum, signal.SIG_IGN)
    sys.stdout.flush()
    sys.stderr.flush()
    os.write(sys.stderr.fileno(), f"{message}\n".encode())  # one write: workers share stderr
    logging.shutdown()  # the job's run.log
    os._exit(code)


@contextmanager
def interrupts_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP until the block ends, then deliver the first as usual:
    a write is never cut in half.

    mcap's Writer is not safe against a KeyboardInterrupt inside add_message: a chunk being
    finished is lost while the file's statistics still count its messages.
    """
    if not on_main_thread():
        yield  # signal handlers belong to the main thread
        return
    pending: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        pending.append(signum)

    previous = {signum: signal.signal(signum, hold) for signum in HANDLED}
    try:
        yield
    finally:
        restore(previous)
        if pending:
            signal.raise_signal(pending[0])
