"""troop.app.signals with real signals, in-process: SIGINT, SIGTERM and SIGHUP raised inside the
loop are held until the step's writes are done, then finish the run as incomplete with the
signal's name as the reason, and give the exit status 128 + its number."""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterator

import pytest
from support.runs import Kept, composed

from troop.app import signals
from troop.app.lifecycle import record_run
from troop.app.recorders import make_header
from troop.core.loop import run_steps
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.state import StepRecord
from troop.record.recorder import RunOutcome


@pytest.fixture
def handlers() -> Iterator[None]:
    """troop's handlers for the test, pytest's own again after it. Before them, a signal that
    troop does not take over fails the test (instead of ending the test process)."""
    saved = {s: signal.getsignal(s) for s in signals.HANDLED}

    def not_handled(signum: int, frame: object) -> None:
        pytest.fail(f"{signal.Signals(signum).name} was not handled")

    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, not_handled)
    signals.started()
    try:
        yield
    finally:
        for signum, handler in saved.items():
            signal.signal(signum, handler)


class Signaller(Kept):
    """Keeps what it is handed, and sends `signum` to this process while it records step `at`."""

    def __init__(self, at: int, signum: int) -> None:
        super().__init__()
        self.at, self.signum = at, signum

    def record(self, step: StepRecord) -> None:
        if step.step == self.at:
            signal.raise_signal(self.signum)
        super().record(step)


@pytest.mark.parametrize(
    ("signum", "reason", "status"),
    [
        (signal.SIGINT, "KeyboardInterrupt", 130),
        (signal.SIGTERM, "SIGTERM", 143),
        (signal.SIGHUP, "SIGHUP", 129),
    ],
)
def test_a_signal_in_a_write_is_held_then_finishes_the_run_as_incomplete(
    handlers: None, signum: signal.Signals, reason: str, status: int
) -> None:
    config, resolved = composed("seed=3", "scenario.max_steps=40")
    scenario = build_scenario(config.scenario, config.seed)
    planner = make_planner(config.planner, scenario)
    header = make_header(config, scenario, planner, resolved, "test")
    steps = run_steps(config, scenario, planner)
    sender, log = Signaller(at=6, signum=signum), Kept()
    with pytest.raises(KeyboardInterrupt) as raised:
        record_run(steps, lambda: header, [sender], log)
    # held until every recorder had step 6: the log, fed after the sender, has it too
    assert [s.step for s in log.steps] == list(range(7))
    assert log.outcome == RunOutcome(complete=False, steps=6, reason=reason)
    assert signals.reason(raised.value) == reason
    assert signals.exit_status(raised.value) == status


def test_the_handlers_are_back_after_a_held_block(handlers: None) -> None:
    before: dict[signal.Signals, Callable[..., object] | int | None] = {
        s: signal.getsignal(s) for s in signals.HANDLED
    }
    with signals.interrupts_held():
        assert all(signal.getsignal(s) is not before[s] for s in signals.HANDLED)
    assert {s: signal.getsignal(s) for s in signals.HANDLED} == before
    with pytest.raises(signals.Interrupted) as raised, signals.interrupts_held():
        signal.raise_signal(signal.SIGTERM)
        signal.raise_signal(signal.SIGHUP)  # the first one held is the one delivered
    assert raised.value.signum == signal.SIGTERM


def test_a_plain_keyboard_interrupt_is_taken_as_the_signal_raised(
    handlers: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ray's ray.get raises a plain KeyboardInterrupt whatever the handler raised: the exit
    status and the message still name the signal."""
    monkeypatch.setattr(signals, "RAISED", [])
    plain = KeyboardInterrupt()
    assert signals.as_raised(plain) is plain  # no signal came: a plain Ctrl-C
    with pytest.raises(signals.Interrupted) as raised:
        signal.raise_signal(signal.SIGTERM)
    assert signals.as_raised(plain) is raised.value
    assert signals.exit_status(signals.as_raised(plain)) == 143
    assert signals.named(signals.as_raised(plain)) == " (SIGTERM)"


def test_a_blocked_signal_is_unblocked_for_the_job(handlers: None) -> None:
    """A Ray worker blocks SIGINT: troop unblocks it while a job runs (a Ctrl-C passed on must
    arrive) and blocks it again after the job."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGINT])
    try:
        signals.started()
        assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])
        signals.end_job()
        assert signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def test_the_interrupt_behind_a_failed_cleanup_is_found(monkeypatch: pytest.MonkeyPatch) -> None:
    """A library whose cleanup fails while a signal unwinds it (OmegaConf's, between a sweep's
    jobs) raises another error: the interrupt behind it is found, so the sweep ends as
    interrupted (one line, exit 128 + n), not as that error."""
    error = signals.Interrupted(signal.SIGTERM)
    monkeypatch.setattr(signals, "RAISED", [error])
    try:
        try:
            raise error
        finally:
            raise AttributeError("'NoneType' object has no attribute '_invalidate_flags_cache'")
    except AttributeError as cleanup:
        assert signals.interrupt_behind(cleanup) is error
    assert signals.interrupt_behind(ValueError("no signal behind it")) is None
    monkeypatch.setattr(signals, "RAISED", [])
    assert signals.interrupt_behind(AttributeError()) is None  # no signal was raised


def test_the_disposition_of_sigterm_is_read_from_proc(handlers: None) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    assert signals.sigterm_disposition(os.getpid()) == "default"
    with signals.ignored():  # drops by a handler: not the parked worker's SIG_IGN
        assert signals.sigterm_disposition(os.getpid()) == "caught"
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    assert signals.sigterm_disposition(os.getpid()) == "ignored"
    assert signals.sigterm_disposition(2**22 + 1) is None  # beyond Linux's largest pid


def parked_worker() -> None:
    signals.park(3)


def test_a_parked_worker_is_settled_and_waits_for_its_pools_teardown() -> None:
    """A worker done with its files ignores signals and stays (loky would kill its other
    workers on an exit); its sweep sees it as settled and tears it down."""
    worker = multiprocessing.get_context("spawn").Process(target=parked_worker)
    worker.start()
    try:
        deadline = time.monotonic() + 60
        while not signals.settled(worker):
            assert time.monotonic() < deadline, "the worker did not park within 60 s"
            worker.join(0.05)
        os.kill(worker.pid, signal.SIGTERM)  # ignored
        worker.join(0.5)
        assert worker.exitcode is None
        assert not signals.catches(worker.pid)  # a sweep's signal would not be sent to it again
    finally:
        worker.kill()
        worker.join()
    assert worker.exitcode == -signal.SIGKILL


def worker_importing_troop() -> None:
    import troop.app.cli  # noqa: F401  (as a joblib worker unpickling its first job)

    time.sleep(60)


def test_a_pool_worker_that_imported_troop_parks_on_a_signal() -> None:
    """From troop's import on (a worker setting up its first job), a signal parks a pool worker
    instead of ending it: loky would kill the others with it, cutting their files short."""
    worker = multiprocessing.get_context("spawn").Process(target=worker_importing_troop)
    worker.start()
    try:
        deadline = time.monotonic() + 60
        while signals.sigterm_disposition(worker.pid) != "caught":
            assert time.monotonic() < deadline, "troop's import set no handler within 60 s"
            worker.join(0.05)
        os.kill(worker.pid, signal.SIGTERM)
        while not signals.settled(worker):
            assert time.monotonic() < deadline, "the worker did not park within 60 s"
            worker.join(0.05)
        assert worker.exitcode is None  # parked, not ended by the signal
    finally:
        worker.kill()
        worker.join()
