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


class Recording:
    """One run's recorders from start to close: `start` them in order, then `log`, with the
    run's header (made by `header`, once, if there is any recorder); `record` every step;
    `close` them all once, `log` last. Starting, each step's writes and closing hold the signals
    until they are done."""

    def __init__(
        self,
        header: Callable[[], RunHeader],
        recorders: Sequence[Recorder],
        log: Recorder | None = None,
    ) -> None:
        self.header, self.log = header, log
        self.every = [*recorders, *([log] if log is not None else [])]
        self.started: list[Recorder] = []
        self.tally = RunTally()

    @property
    def silent(self) -> bool:
        """Whether there is no recorder: only the tally takes the steps."""
        return not self.every

    def start(self) -> None:
        if self.every:
            with interrupts_held():  # a signal now arrives once all are open: it closes them
                shared = self.header()
                for recorder in self.every:
                    recorder.start(shared)
                    self.started.append(recorder)

    def record(self, step: StepRecord) -> None:
        with interrupts_held():
            self.write(step)
        self.tally.add(step)

    def write(self, step: StepRecord) -> None:
        """The step to every recorder (the signals held by the caller, around many runs'
        writes), not yet counted: `tally.add` it once they are delivered."""
        for recorder in self.every:
            recorder.record(step)

    def close(self, error: BaseException | None = None) -> RunOutcome:
        """Close every recorder that started, `log` after every other one also when one of
        them raises: complete, or (after `error`: an exception or a signal) incomplete, the
        reason the exception's name or the signal's."""
        tally = self.tally
        if error is not None:
            outcome = RunOutcome(complete=False, steps=tally.steps, reason=signals.reason(error))
        else:
            reason = ALL_ARRIVED if tally.all_arrived else MAX_STEPS
            outcome = RunOutcome(complete=True, steps=tally.steps, reason=reason)

        def close(recorder: Recorder) -> None:
            with interrupts_held():
                recorder.close(outcome)

        started, self.started = self.started, []
        with ExitStack() as last, ExitStack() as first:
            for recorder in started:
                (last if recorder is self.log else first).callback(close, recorder)
        return outcome

    def run(self, steps: Iterable[StepRecord]) -> tuple[RunTally, RunOutcome]:
        """Start, record every step of `steps`, close. An exception or a signal closes
        everything as incomplete and is raised again."""
        try:
            self.start()
            for step in steps:
                self.record(step)
        except BaseException as error:
            self.close(error)
            raise
        return self.tally, self.close()


def record_run(
    steps: Iterable[StepRecord],
    header: Callable[[], RunHeader],
    recorders: Sequence[Recorder],
    log: Recorder | None = None,
) -> tuple[RunTally, RunOutcome]:
    """The `Recording` of `recorders` and `log` of every step of `steps`."""
    return Recording(header, recorders, log).run(steps)
