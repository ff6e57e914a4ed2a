"""A run's recorders from start to close: whatever happens, every recorder that started is
closed, the log (`run.mcap`, the source of truth) last, and marked complete or incomplete."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from contextlib import ExitStack

from troop.app import signals
from troop.app.signals import interrupts_held
from troop.core.loop import RunTally
from troop.core.state import StepRecord
from troop.log_contract import ALL_ARRIVED, MAX_STEPS
from troop.record.recorder import Recorder, RunHeader, RunOutcome


def record_run(
    steps: Iterable[StepRecord],
    header: Callable[[], RunHeader],
    recorders: Sequence[Recorder],
    log: Recorder | None = None,
) -> tuple[RunTally, RunOutcome]:
    """Start `recorders` in order, then `log`, with the run's header (made by `header`, once,
    if there is any recorder); feed them every step; close them all.

    Closing goes through exit stacks: `log` is closed after every other recorder, also when
    one of them (or the run) raised. An exception or a signal closes everything as incomplete
    (the reason: the exception's name, or the signal's) and is raised again. Starting, each
    step's writes and closing hold the signals until they are done.
    """
    tally = RunTally()
    outcome = [RunOutcome(complete=False, steps=0, reason="not started")]
    every = [*recorders, *([log] if log is not None else [])]

    def close(recorder: Recorder) -> None:
        with interrupts_held():
            recorder.close(outcome[0])

    with ExitStack() as last, ExitStack() as first:
        try:
            if every:
                with interrupts_held():  # a signal now arrives once all are open: it closes them
                    shared = header()
                    for recorder in every:
                        recorder.start(shared)
                        (last if recorder is log else first).callback(close, recorder)
            for step in steps:
                with interrupts_held():
                    for recorder in every:
                        recorder.record(step)
                tally.add(step)
        except BaseException as error:
            outcome[0] = RunOutcome(complete=False, steps=tally.steps, reason=signals.reason(error))
            raise
        reason = ALL_ARRIVED if tally.all_arrived else MAX_STEPS
        outcome[0] = RunOutcome(complete=True, steps=tally.steps, reason=reason)
    return tally, outcome[0]
