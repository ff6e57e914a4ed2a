"""Runs made in-process for the tests, with the app's own pieces: the shipped configs composed
by Hydra, the run's header (`troop.app.recorders.make_header`) and the recorder lifecycle
(`troop.app.lifecycle.record_run`), as `troop.app.session.run` does it, without the CLI."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from troop.app import configs
from troop.app.lifecycle import record_run
from troop.app.recorders import make_header
from troop.config.schema import Config, PlannerConfig
from troop.core.loop import RunTally, run_steps, simulate
from troop.core.planners import make_planner
from troop.core.planners.base import CostTerms
from troop.core.scenario import Scenario, build_scenario
from troop.core.seeding import stream
from troop.core.state import StepRecord
from troop.log_contract import LOG_FILE, RECORDING_FILE
from troop.record.mcap.recorder import McapRecorder
from troop.record.recorder import Recorder, RunHeader, RunOutcome


def composed(*overrides: str) -> tuple[Config, dict[str, Any]]:
    """The checked Config of `python -m troop.run OVERRIDES...` and its resolved form (what the
    log holds as troop.config)."""
    cfg = configs.composed(*overrides)
    return configs.load_config(cfg), configs.resolved_config(cfg)


def simulated(
    scenario: Scenario, planner: PlannerConfig, seed: int
) -> tuple[RunTally, np.ndarray, list[StepRecord]]:
    """Simulate `scenario` with `planner` and the seed's perturbation stream, in memory: the
    tally, the (K+1, m, 2) positions and every record the loop handed out."""
    tally = RunTally()
    records = []
    for record in simulate(scenario, make_planner(planner, scenario), stream(seed, "perturbation")):
        tally.add(record)
        records.append(record)
    return tally, np.stack([record.positions for record in records]), records


@dataclass
class Kept:
    """A recorder that keeps everything it is handed: the header, every step, the outcome."""

    path: Path | None = None
    header: RunHeader | None = None
    steps: list[StepRecord] = field(default_factory=list)
    outcome: RunOutcome | None = None

    def start(self, header: RunHeader) -> None:
        self.header = header

    def record(self, step: StepRecord) -> None:
        self.steps.append(step)

    def close(self, outcome: RunOutcome) -> None:
        self.outcome = outcome

    @property
    def positions(self) -> np.ndarray:
        """(K+1, m, 2) the poses handed out, k = 0..K."""
        return np.stack([step.positions for step in self.steps])

    @property
    def arrived(self) -> np.ndarray:
        """(K+1, m) the arrival flags handed out."""
        return np.stack([step.arrived for step in self.steps])

    @property
    def costs(self) -> list[CostTerms]:
        """The cost terms of steps k = 0..K-1 (none at the final pose)."""
        return [step.costs for step in self.steps if step.costs is not None]


@dataclass
class Run:
    """A run recorded in-process, with what the loop handed out (`kept`)."""

    config: Config
    scenario: Scenario
    header: RunHeader
    kept: Kept
    tally: RunTally
    outcome: RunOutcome
    folder: Path | None


def record(
    config: Config,
    resolved: dict[str, Any],
    folder: Path | None = None,
    *,
    rrd: bool = False,
    mcap: bool = False,
    also: Sequence[Recorder] = (),
    recording_id: str = "test",
    block_bytes: int = 0,
) -> Run:
    """Run `config` and record it: run.rrd (`rrd`) and/or run.mcap (`mcap`, the log, closed
    last) into `folder`, then the recorders in `also`, then a `Kept` recorder. run.rrd's blocks
    are `record.block_steps` steps each unless `block_bytes` says what they fill up to (the
    CLI's: `troop.record.rerun.scale.BLOCK_BYTES`)."""
    scenario = build_scenario(config.scenario, config.seed)
    planner = make_planner(config.planner, scenario)
    header = make_header(config, scenario, planner, resolved, recording_id)
    recorders: list[Recorder] = []
    if rrd:
        from troop.record.rerun.recorder import RerunRecorder

        assert folder is not None
        recorders.append(RerunRecorder(config.record, folder / RECORDING_FILE, block_bytes))
    kept = Kept()
    recorders += [*also, kept]
    log = None
    if mcap:
        assert folder is not None
        log = McapRecorder(folder / LOG_FILE)
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    steps = run_steps(config, scenario, planner)
    tally, outcome = record_run(steps, lambda: header, recorders, log)
    return Run(config, scenario, header, kept, tally, outcome, folder)


class Interrupt:
    """A recorder that raises KeyboardInterrupt when handed step `at`, as Ctrl-C would inside
    the loop."""

    path: Path | None = None

    def __init__(self, at: int) -> None:
        self.at = at

    def start(self, header: RunHeader) -> None:
        pass

    def record(self, step: StepRecord) -> None:
        if step.step == self.at:
            raise KeyboardInterrupt

    def close(self, outcome: RunOutcome) -> None:
        pass
