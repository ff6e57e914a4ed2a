"""troop.app.lifecycle.record_run: every recorder started with the one header, fed every step
and closed once, the log last, with the run's outcome (complete, or incomplete with what stopped
it)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import pytest
from support.mcap_log import read_log
from support.runs import Kept, composed

from troop.app.lifecycle import record_run
from troop.app.recorders import make_header
from troop.config.schema import Config
from troop.core.loop import run_steps
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.state import StepRecord
from troop.log_contract import LOG_FILE
from troop.record.mcap.recorder import McapRecorder
from troop.record.recorder import RunHeader, RunOutcome


class Journal:
    """A recorder that writes what happens to it into a shared journal."""

    path: Path | None = None

    def __init__(self, name: str, journal: list[str], fail_at: int | None = None) -> None:
        self.name, self.journal, self.fail_at = name, journal, fail_at

    def start(self, header: RunHeader) -> None:
        self.journal.append(f"start {self.name}")

    def record(self, step: StepRecord) -> None:
        if step.step == self.fail_at:
            raise RuntimeError(f"{self.name} failed")

    def close(self, outcome: RunOutcome) -> None:
        self.journal.append(f"close {self.name}: {outcome.complete} {outcome.reason}")


def steps_of(config: Config) -> tuple[RunHeader, Iterator[StepRecord]]:
    scenario = build_scenario(config.scenario, config.seed)
    planner = make_planner(config.planner, scenario)
    header = make_header(config, scenario, planner, {}, "rid")
    return header, run_steps(config, scenario, planner)


def test_a_run_to_max_steps_is_complete_and_every_recorder_saw_every_step(
    compose_config: Callable[..., Config],
) -> None:
    header, steps = steps_of(compose_config("scenario.max_steps=9"))
    first, log = Kept(), Kept()
    tally, outcome = record_run(steps, lambda: header, [first], log)
    assert outcome == RunOutcome(complete=True, steps=9, reason="max_steps")
    assert tally.steps == 9 and not tally.all_arrived
    for kept in (first, log):
        assert kept.header is header and kept.outcome == outcome
        assert [s.step for s in kept.steps] == list(range(10))


def test_a_run_where_all_arrive_says_so(compose_config: Callable[..., Config]) -> None:
    header, steps = steps_of(compose_config("scenario=two_groups", "seed=3"))
    tally, outcome = record_run(steps, lambda: header, [Kept()])
    assert tally.all_arrived
    assert outcome == RunOutcome(complete=True, steps=tally.steps, reason="all arrived")
    assert 0 < tally.steps < 1000


def test_a_failing_recorder_closes_all_incomplete_and_the_log_last(
    compose_config: Callable[..., Config],
) -> None:
    header, steps = steps_of(compose_config("scenario.max_steps=50"))
    journal: list[str] = []
    recorders = [Journal("a", journal), Journal("b", journal, fail_at=4), Journal("c", journal)]
    with pytest.raises(RuntimeError, match="b failed"):
        record_run(steps, lambda: header, recorders, Journal("log", journal))
    assert journal[:4] == ["start a", "start b", "start c", "start log"]
    closes = journal[4:]
    assert sorted(closes[:-1]) == [f"close {n}: False RuntimeError" for n in "abc"]
    assert closes[-1] == "close log: False RuntimeError"  # the log is closed last


def test_an_interrupt_in_the_loop_is_raised_again_after_closing(
    compose_config: Callable[..., Config],
) -> None:
    header, steps = steps_of(compose_config("scenario.max_steps=50"))

    def interrupted() -> Iterator[StepRecord]:
        for step in steps:
            if step.step == 6:
                raise KeyboardInterrupt
            yield step

    log = Kept()
    with pytest.raises(KeyboardInterrupt):
        record_run(interrupted(), lambda: header, [], log)
    assert log.outcome == RunOutcome(complete=False, steps=6, reason="KeyboardInterrupt")
    assert [s.step for s in log.steps] == list(range(6))


def test_the_header_is_made_once_and_only_when_something_records(
    compose_config: Callable[..., Config],
) -> None:
    header, steps = steps_of(compose_config("scenario.max_steps=4"))
    made: list[RunHeader] = []

    def make() -> RunHeader:
        made.append(header)
        return header

    first, log = Kept(), Kept()
    record_run(steps, make, [first], log)
    assert len(made) == 1  # once, shared by both
    assert first.header is log.header is header

    def never() -> RunHeader:
        raise AssertionError("no recorder: the header (and its map) is never made")

    _, quiet = steps_of(compose_config("scenario.max_steps=4"))
    tally, outcome = record_run(quiet, never, [])
    assert tally.steps == 4 and outcome.complete


class FailsToClose(Journal):
    def close(self, outcome: RunOutcome) -> None:
        super().close(outcome)
        raise OSError(f"{self.name} could not finish its file")


class FailsToStart(Journal):
    def start(self, header: RunHeader) -> None:
        super().start(header)
        raise OSError(f"{self.name} could not open its file")


def test_a_recorder_that_fails_to_close_leaves_the_log_finished(
    compose_config: Callable[..., Config], tmp_path: Path
) -> None:
    """The bug this lifecycle fixes: a Rerun close that raises once left run.mcap footerless."""
    config, logged = composed("scenario.max_steps=7")
    header, steps = steps_of(config)
    header = replace(header, config=logged)  # what the MCAP recorder logs as troop.config
    journal: list[str] = []
    path = tmp_path / LOG_FILE
    path.touch()  # claimed by the app before the recorders start
    others = [FailsToClose("a", journal), FailsToClose("b", journal)]
    with pytest.raises(OSError, match="could not finish"):
        record_run(steps, lambda: header, others, McapRecorder(path))
    assert sorted(journal[-2:]) == ["close a: True max_steps", "close b: True max_steps"]
    log = read_log(path)
    assert log.summary is not None  # the footer and summary are written
    assert log.status == {"status": "complete", "steps": 7, "reason": "max_steps"}
    assert len(log.poses) == 8


def test_a_recorder_that_fails_to_start_closes_only_those_started_before_it(
    compose_config: Callable[..., Config],
) -> None:
    header, steps = steps_of(compose_config("scenario.max_steps=5"))
    journal: list[str] = []
    recorders = [Journal("a", journal), FailsToStart("b", journal), Journal("c", journal)]
    with pytest.raises(OSError, match="b could not open"):
        record_run(steps, lambda: header, recorders, Journal("log", journal))
    assert journal == ["start a", "start b", "close a: False OSError"]
