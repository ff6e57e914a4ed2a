"""The simulation loop: plan, move (eq. 14), perturb, keep the safe distance, clamp, repeat.

Plain numpy. `simulate` yields one `StepRecord` per pose; whoever drives it (the app, a study,
a test) decides what to keep: the loop itself writes nothing.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

import numpy as np

from troop.config.schema import ClampAt, Config
from troop.core.behaviour import perturbation_steps
from troop.core.escape import with_escape
from troop.core.planners.base import Plan, Planner
from troop.core.proximity import Proximity
from troop.core.scenario import Scenario
from troop.core.seeding import stream
from troop.core.sensing import FullKnowledge, Sensor, make_sensor
from troop.core.space import heading_vectors, kept_headings, toward
from troop.core.state import StepRecord, TroopState


def initial_state(scenario: Scenario) -> TroopState:
    to_goal = scenario.targets - scenario.starts
    m, dims = scenario.starts.shape
    state = TroopState(
        positions=scenario.starts.copy(),
        displacement=np.zeros((m, dims)),
        headings=toward(to_goal),
        arrived=np.zeros(m, dtype=bool),
        arrival_step=np.full(m, -1),
    )
    return mark_arrivals(state, scenario, 0)


def mark_arrivals(state: TroopState, scenario: Scenario, k: int) -> TroopState:
    """Vehicles within `goal_tolerance` of their goal at pose k have arrived (and stay so)."""
    if scenario.goal_tolerance is None:
        return state
    near = np.linalg.norm(state.positions - scenario.targets, axis=1) <= scenario.goal_tolerance
    new = near & ~state.arrived
    return replace(
        state,
        arrived=state.arrived | near,
        arrival_step=np.where(new, k, state.arrival_step),
    )


def advance(
    state: TroopState,
    plan: Plan,
    scenario: Scenario,
    planner: Planner,
    perturbation_rng: np.random.Generator,
    proximity: Proximity | None = None,
) -> TroopState:
    """Move every vehicle that has not arrived one step along its planned heading (eq. 14),
    lambda_i times the plan's speed; perturb it; keep the planner's safe-distance rule (its pair
    searches start from `proximity`, the pose's; None: one world's of its own)."""
    moving = ~state.arrived
    headings = plan.headings
    lengths = scenario.steps if plan.speeds is None else scenario.steps * plan.speeds
    step = lengths[:, None] * heading_vectors(headings)
    extra = perturbation_steps(perturbation_rng, headings, scenario.steps, planner.perturbation)
    if extra is not None:
        step += extra
    positions = state.positions + np.where(moving[:, None], step, 0.0)
    proximity = Proximity(state.positions) if proximity is None else proximity
    positions = planner.keep_apart(
        positions, moving, scenario.safe_distance, proximity.moved(positions)
    )
    if clamp_at(scenario, planner) is ClampAt.end:
        positions = scenario.world.workspace.clamp(positions)
    return replace(
        state,
        positions=positions,
        displacement=positions - state.positions,
        headings=kept_headings(moving, headings, state.headings),
    )


def clamp_at(scenario: Scenario, planner: Planner) -> ClampAt:
    """Where the loop clamps: the planner's own rule, else the scenario's."""
    return scenario.clamp_at if planner.clamp_at is None else planner.clamp_at


def min_separation(positions: np.ndarray) -> float:
    """Smallest distance between two vehicles (inf for a single vehicle)."""
    return float(Proximity(positions).smallest()[0])


def simulate(
    scenario: Scenario,
    planner: Planner,
    perturbation_rng: np.random.Generator,
    sensor: Sensor | None = None,
) -> Iterator[StepRecord]:
    """Poses k = 0..K of a run, to the arrival of all vehicles or `max_steps`, each with the
    obstacles there, what the troop perceived (`sensor`; None: full knowledge) and the
    planner's decision (none at the final pose K)."""
    world = scenario.world
    sensor = FullKnowledge(world.moving) if sensor is None else sensor
    state = initial_state(scenario)
    proximity = Proximity(state.positions)  # pair searches: a tree every few poses
    k = 0
    while k < scenario.max_steps and not state.arrived.all():
        if clamp_at(scenario, planner) is ClampAt.start:
            state = replace(state, positions=world.workspace.clamp(state.positions))
        obstacles = world.obstacles_at(k)
        perception = sensor.observe(k, state.positions, obstacles)
        started = time.perf_counter()
        proximity = proximity.moved(state.positions)  # the planner's, the separation's, the shift's
        plan = planner.plan(
            state.positions,
            state.predicted,
            scenario.targets,
            state.arrived,
            replace(perception, proximity=proximity),
        )
        seconds = time.perf_counter() - started
        separation = float(proximity.smallest()[0])
        yield StepRecord(k, state, plan.costs, separation, seconds, obstacles, perception)
        state = advance(state, plan, scenario, planner, perturbation_rng, proximity)
        state = mark_arrivals(state, scenario, k + 1)
        k += 1
    obstacles = world.obstacles_at(k)
    perception = sensor.observe(k, state.positions, obstacles)
    yield StepRecord(k, state, None, min_separation(state.positions), 0.0, obstacles, perception)


def run_steps(config: Config, scenario: Scenario, planner: Planner) -> Iterator[StepRecord]:
    """`simulate` a run of `config` (built into `scenario` and `planner`, which escapes local
    minima as config.planner.escape says), every random stream drawn from config.seed."""
    world = scenario.world
    escape = stream(config.seed, "escape")
    planner = with_escape(planner, config.planner.escape, scenario, escape)
    sensor = make_sensor(
        config.sensing,
        scenario.n_vehicles,
        world.obstacles,
        world.moving,
        stream(config.seed, "sensing"),
    )
    return simulate(scenario, planner, stream(config.seed, "perturbation"), sensor)


@dataclass
class RunTally:
    """What a run amounts to, gathered record by record: `add` every StepRecord in order."""

    steps: int = 0  # steps taken so far (poses with a decision)
    min_separation: float = float("inf")  # over every pose so far
    planner_seconds: list[float] = field(default_factory=list)  # per step
    last: StepRecord | None = None  # the latest pose

    def add(self, record: StepRecord) -> None:
        if record.costs is not None:
            self.steps += 1
            self.planner_seconds.append(record.planner_seconds)
        self.min_separation = min(self.min_separation, record.min_separation)
        self.last = record

    @property
    def arrival_step(self) -> np.ndarray:
        """(m,) first pose within tolerance of each vehicle, -1 if none (empty before any)."""
        return np.empty(0, dtype=int) if self.last is None else self.last.state.arrival_step

    @property
    def all_arrived(self) -> bool:
        return self.last is not None and bool(self.last.arrived.all())
