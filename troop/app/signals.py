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
  them to finish their files before it stops itself. A worker whose job was interrupted says so
  (`end_worker`); one between jobs takes no other job. Either then ignores the three signals
  and waits for its sweep to tear the pool down (`park`): loky kills every worker of a pool
  as soon as one exits, which would cut short the files another worker is still finishing. On
  Linux the sweep sees that state in /proc (`settled`); elsewhere its workers exit instead and
  it waits for their exits. Workers that are not its children (a local Ray's:
  troop.app.ray_local) are reached through `OTHER_WORKERS`; such a worker, its job interrupted,
  waits for its sweep to shut it down.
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
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from types import FrameType
from typing import Any, NoReturn

HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
WORKERS_SECONDS = 20.0  # how long a sweep waits for its workers to finish their files
PARKED_SECONDS = 3 * WORKERS_SECONDS  # how long a settled worker waits for its pool's teardown
STARTING_MESSAGE = "troop: error: interrupted before the run started; no run.mcap written"
WAITS_FOR_SHUTDOWN = "TROOP_WAIT_FOR_SHUTDOWN"  # set for a local Ray's workers (ray_local)

# pass a signal on to workers that are not this process's children: each is called with the
# signal and the monotonic deadline to finish by (troop.app.ray_local adds a local Ray's)
OTHER_WORKERS: list[Callable[[int, float], None]] = []
RAISED: list[KeyboardInterrupt] = []  # what `stop` raised, first to last
UNBLOCKED: list[set[signal.Signals]] = []  # what `started` unblocked, until `end_job`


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
    error = KeyboardInterrupt() if signum == signal.SIGINT else Interrupted(signum)
    RAISED.append(error)
    raise error


def interrupt_behind(error: BaseException) -> KeyboardInterrupt | None:
    """The interrupt that `error` was raised while handling (a library's cleanup that fails as
    the signal unwinds it: OmegaConf's, between a sweep's jobs), if a signal was raised."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while RAISED and cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return cause
        seen.add(id(cause))
        cause = cause.__context__
    return None


def as_raised(error: KeyboardInterrupt) -> KeyboardInterrupt:
    """The interrupt as `stop` raised it: Ray's ray.get turns whatever a handler raised into a
    plain KeyboardInterrupt, which would lose the signal (its name, its exit status)."""
    if type(error) is KeyboardInterrupt and RAISED:
        return RAISED[0]
    return error


def started() -> None:
    """From now on a signal raises KeyboardInterrupt (or Interrupted), which finishes what was
    opened. One that this thread blocks is unblocked until `end_job` (a Ray worker blocks
    SIGINT: its sweep's Ctrl-C, passed on, would never arrive)."""
    if on_main_thread():
        for signum in HANDLED:
            signal.signal(signum, stop)
        blocked = signal.pthread_sigmask(signal.SIG_UNBLOCK, HANDLED)
        UNBLOCKED.append({signum for signum in HANDLED if signum in blocked})


def pass_on(signum: int, timeout: float = WORKERS_SECONDS) -> None:
    """Send `signum` to this process's worker processes and wait (up to `timeout`) until they
    have ended: a worker in a job finishes its files first (a pool that is torn down after
    this kills its workers, and a killed worker's run.mcap would be cut short)."""
    workers = [w for w in multiprocessing.active_children() if catches(w.pid)]
    for worker in workers:
        if worker.pid is not None:
            with suppress(ProcessLookupError):
                os.kill(worker.pid, signum)
    deadline = time.monotonic() + timeout
    for others in OTHER_WORKERS:
        others(signum, deadline)
    for worker in workers:
        while not settled(worker) and time.monotonic() < deadline:
            worker.join(0.02)


def sigterm_disposition(pid: int | None) -> str | None:
    """What a process does with SIGTERM, from /proc (Linux): "caught", "ignored" or "default";
    None where there is no /proc or the process has gone. troop's handlers set all three
    signals alike, so SIGTERM tells for all of them."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return None
    masks = dict(line.split(":", 1) for line in lines if line.startswith(("SigIgn", "SigCgt")))
    bit = 1 << (signal.SIGTERM - 1)
    if int(masks["SigCgt"], 16) & bit:
        return "caught"
    return "ignored" if int(masks["SigIgn"], 16) & bit else "default"


def catches(pid: int | None) -> bool:
    """Whether a worker has troop's handlers (from its first job on; True where that cannot be
    seen). One that has none has run no job: a signal would only end it, and loky would kill
    the others with it."""
    return sigterm_disposition(pid) in ("caught", None)


def settled(worker: multiprocessing.process.BaseProcess) -> bool:
    """Whether a signalled worker is done: it has exited, or it is parked (ignores signals)."""
    return worker.exitcode is not None or sigterm_disposition(worker.pid) == "ignored"


def in_worker() -> bool:
    """Whether this is a worker process that its sweep stops: one of a local pool (joblib's loky
    workers) or of a local Ray that troop started (`waits_for_shutdown`)."""
    return multiprocessing.parent_process() is not None or waits_for_shutdown()


def waits_for_shutdown() -> bool:
    """Whether this is a worker of a local Ray that troop started (troop.app.ray_local sets
    WAITS_FOR_SHUTDOWN for them): its job interrupted, it waits until its sweep shuts that Ray
    down. Exiting would have Ray retry the job (in a new worker, clearing the folder just
    finished) and going back to Ray would start the sweep's next job on it."""
    return bool(os.environ.get(WAITS_FOR_SHUTDOWN)) and "ray" in sys.modules


@contextmanager
def ignored() -> Iterator[None]:
    """Drop the three while the command reports an interrupt it is already stopping for (the
    same Ctrl-C reaches a worker from the terminal and from its sweep). Dropped by a handler,
    not SIG_IGN, which marks a parked worker (`settled`)."""
    if not on_main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, dropped) for signum in HANDLED}
    try:
        yield
    finally:
        restore(previous)


def dropped(signum: int, frame: FrameType | None) -> None:
    """A signal taken and dropped (`ignored`)."""


def restore(previous: dict[signal.Signals, Any]) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, signal.SIG_DFL if handler is None else handler)


def end_job() -> None:
    """After a sweep job in a local pool's worker process: between jobs a signal parks the
    worker (`between_jobs`: its sweep is stopping). What `started` unblocked is blocked again
    (in a Ray worker, which keeps troop's handlers)."""
    if not on_main_thread():
        return
    take_over_pool_worker()
    while UNBLOCKED:
        signal.pthread_sigmask(signal.SIG_BLOCK, UNBLOCKED.pop())


def end_worker(message: str, code: int) -> NoReturn:
    """A worker whose job was interrupted: say so, then wait to be torn down (`park`; a local
    Ray's worker: to be shut down), its sweep is stopping."""
    for signum in HANDLED:
        signal.signal(signum, dropped)  # not yet SIG_IGN: its sweep would take it as done
    sys.stdout.flush()
    sys.stderr.flush()
    os.write(sys.stderr.fileno(), f"{message}\n".encode())  # one write: workers share stderr
    logging.shutdown()  # the job's run.log
    while waits_for_shutdown():  # its CPU stays taken: Ray starts no other job on it
        time.sleep(60)
    park(code)


def take_over_pool_worker() -> None:
    """In a local pool's worker process (joblib's loky), from troop's import on (its first job)
    and between jobs: a signal parks it (`between_jobs`). Left to the default, a worker set up
    for its first job would die of it and loky would kill the others with it."""
    if on_main_thread() and multiprocessing.parent_process() is not None:
        for signum in HANDLED:
            signal.signal(signum, between_jobs)


def between_jobs(signum: int, frame: FrameType | None) -> NoReturn:
    """A local pool's worker signalled between jobs: its sweep is stopping, so it starts no
    other job (`park`)."""
    park(128 + signum)


def park(code: int) -> NoReturn:
    """A pool worker done with its files: ignore the three signals (what its sweep's `settled`
    sees) and wait for the pool's teardown (at most PARKED_SECONDS, or until the sweep is gone),
    then exit with `code`. Without /proc the sweep waits for exits instead: exit now."""
    for signum in HANDLED:
        signal.signal(signum, signal.SIG_IGN)
    sweep, deadline = os.getppid(), time.monotonic() + PARKED_SECONDS
    seen = sigterm_disposition(os.getpid()) is not None  # what its sweep can see
    while seen and os.getppid() == sweep and time.monotonic() < deadline:
        time.sleep(0.05)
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
