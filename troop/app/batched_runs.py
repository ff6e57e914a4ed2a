"""Sweep jobs of one config that differ only in their seed, run as one batched simulation
(`troop.core.worlds`), each job's folder written as its run alone writes it.

Each job takes its folder's lock, is skipped or cleared as `troop.app.jobs` does, is prepared
(a failure is that job's alone: failed.json), then its recorders start. The worlds are stepped
together; every world's records feed its own recorders, and a world that ends is closed,
measured and given its run.json at once. A job the batch cannot step exactly runs alone.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack, suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from troop.app import signals
from troop.app.jobs import LOCKED, job_error, job_start
from troop.app.report import describe_line
from troop.app.session import (
    OpenRun,
    Prepared,
    built,
    finish_run,
    judged,
    opened,
    prepare,
    reseeded,
    run_prepared,
)
from troop.app.signals import interrupts_held
from troop.app.sweep import job_lock
from troop.core.loop import RunTally
from troop.core.planners.contour import ContourPlanner
from troop.core.seeding import stream
from troop.core.state import StepRecord
from troop.core.worlds import WorldsPose, batchable, simulate_worlds


@dataclass
class BatchJob:
    """One sweep job of a batch, from its lock to its outcome."""

    resolved: dict[str, Any]  # the job's resolved config (what its run.json digests)
    composed: Callable[[], DictConfig]  # its composed config without Hydra's section, when asked
    out_dir: Path
    name: str  # its overrides, as its failure lines name it
    log_here: Callable[[], None]  # point the logging at its run.log (for its run's own lines)
    done: Callable[[str], None]  # called once with the job's outcome line
    held: ExitStack = field(default_factory=ExitStack)  # its folder's lock
    claim: ExitStack = field(default_factory=ExitStack)  # its claimed outputs
    started: float = 0.0  # perf_counter when its run began
    prepared: Prepared | None = None
    current: OpenRun | None = None  # while its recorders are open
    ended: bool = False

    def end(self, outcome: str) -> None:
        self.current, self.ended = None, True
        self.held.close()
        self.done(outcome)

    def fail(self, error: BaseException) -> None:
        """Close what the job opened as incomplete after `error`; an exception is its failure
        (failed.json), a signal leaves it as it is."""
        current, self.current = self.current, None
        with suppress(Exception):  # what its recorders say goes to its run.log, if that can be
            self.log_here()
        try:
            if current is not None:
                try:
                    current.recording.close(error)
                finally:
                    self.claim.__exit__(type(error), error, error.__traceback__)
        finally:
            if isinstance(error, Exception):
                self.end(job_error(self.out_dir, self.name, error))
            self.held.close()

    def count(self, step: StepRecord) -> None:
        """A step its recorders took; after its last pose, the run is finished."""
        assert self.current is not None
        self.current.recording.tally.add(step)
        if step.costs is None:
            self.finish()

    def settle(self, tally: RunTally) -> None:
        """Its run's tally, made without its records (`Tallies`); the run is finished."""
        if self.current is not None:  # else failed: its world ran on, unrecorded
            self.current.recording.tally = tally
            self.finish()

    def finish(self) -> None:
        """After its last pose: close its recorders, then timing, metrics and run.json."""
        assert self.current is not None
        current = self.current
        try:
            self.log_here()  # what its recorders and metrics say goes to its run.log
            outcome = current.recording.close()
            self.current = None
            self.claim.close()
            tally = finish_run(current, outcome)
        except Exception as error:
            self.fail(error)
            return
        assert self.prepared is not None  # its run finished
        self.end(describe_line(tally, judged(self.prepared)))


def begin(job: BatchJob, like: Prepared | None = None) -> None:
    """Lock, check and prepare the job (`like`: a job of its batch prepared already): it ends
    here when it is not to run or fails."""
    if not job.held.enter_context(job_lock(job.out_dir)):
        job.end(LOCKED)
        return
    early = job_start(job.resolved, job.out_dir, job.name)
    if early is not None:
        job.end(early)
        return
    job.started = time.perf_counter()
    try:
        checked = None if like is None else reseeded(like, job.resolved)
        job.prepared = prepare(job.composed()) if checked is None else built(*checked)
    except Exception as error:
        job.fail(error)


def run_alone(job: BatchJob, prepared: Prepared) -> None:
    """A job the batch cannot step exactly: its run alone, as `troop.app.jobs` runs it."""
    try:
        job.log_here()
        tally = run_prepared(prepared, job.out_dir, job.started, True)
    except Exception as error:
        job.fail(error)
        return
    job.end(describe_line(tally, judged(prepared)))


def step_together(jobs: Sequence[BatchJob]) -> None:
    """Open every job's recorders, step their worlds as one batch, feed each its records."""
    for job in jobs:
        assert job.prepared is not None
        try:
            job.log_here()  # what its recorders say on opening goes to its run.log
            job.current = job.claim.enter_context(
                opened(job.prepared, job.out_dir, job.started, True)
            )
            job.current.recording.start()
        except Exception as error:
            job.fail(error)
    live = [job for job in jobs if not job.ended]
    if not live:
        return
    prepared = [job.prepared for job in live if job.prepared is not None]
    scenarios = [p.scenario for p in prepared]
    rngs = [stream(p.config.seed, "perturbation") for p in prepared]
    planner = prepared[0].planner
    assert isinstance(planner, ContourPlanner)  # batchable
    silent = all(job.current is None or job.current.recording.silent for job in live)
    tallies = Tallies(len(live)) if silent else None
    try:
        for pose in simulate_worlds(scenarios, planner, rngs):
            if tallies is not None:
                tallies.add(pose)
                for w, step in pose.ended:
                    live[w].settle(tallies.tally(w, step))
                continue
            with interrupts_held():  # once around every world's writes of this step
                written = [(live[w], step) for w, step in pose.records() if feed(live[w], step)]
            for job, step in written:
                job.count(step)
    except Exception as error:  # the batch itself: every job still running fails with it
        for job in live:
            if not job.ended:
                job.fail(error)


class Tallies:
    """The tallies of worlds whose runs record nothing, kept over the batch: per world its
    smallest separation so far, per pose the planner seconds each live world took (a world
    is live from pose 0 until it ends). A world's RunTally, made at its final pose, is the one
    its records would have added up to."""

    def __init__(self, worlds: int) -> None:
        self.min_separation = np.full(worlds, np.inf)  # (W,)
        self.seconds: list[float] = []  # per pose

    def add(self, pose: WorldsPose) -> None:
        if pose.batch is not None:
            worlds = pose.batch.worlds
            self.min_separation[worlds] = np.minimum(self.min_separation[worlds], pose.separation)
            self.seconds.append(pose.seconds)

    def tally(self, world: int, final: StepRecord) -> RunTally:
        """World `world`'s tally, given its final record (poses 0..K-1 had a decision)."""
        steps = final.step
        tally = RunTally(steps, float(self.min_separation[world]), self.seconds[:steps])
        tally.add(final)
        return tally


def feed(job: BatchJob, step: StepRecord) -> bool:
    """One pose of the job's world to its recorders (none once it failed) -> whether they
    took it."""
    if job.current is None:  # failed: its world runs on, unrecorded
        return False
    try:
        job.current.recording.write(step)
    except Exception as error:
        job.fail(error)
        return False
    return True


def run_batch(jobs: Sequence[BatchJob]) -> None:
    """Run every job that `begin` left to run (configs that differ only in their seed), those
    `batchable` together.
    A signal closes every open run as incomplete and is raised again."""
    signals.started()
    try:
        together = []
        for job in jobs:
            prepared = job.prepared
            if job.ended or prepared is None:
                continue
            if batchable(prepared.config, prepared.scenario, prepared.planner):
                together.append(job)
            else:
                run_alone(job, prepared)
        step_together(together)
    except BaseException as error:  # a signal (jobs' own exceptions are their failures)
        opened_runs = [job for job in jobs if job.current is not None]
        for job in jobs:
            if job.current is not None:
                job.fail(error)
            job.held.close()
        if opened_runs:
            say(
                f"troop: error: interrupted{signals.named(error)}; the run.mcap of the "
                f"{len(opened_runs)} runs in progress are finished and marked incomplete"
            )
        raise
    finally:
        signals.end_job()


def say(line: str) -> None:
    with suppress(OSError):
        print(line, file=sys.stderr, flush=True)
