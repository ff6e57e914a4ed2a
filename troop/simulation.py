"""The simulation loop: plan, move (eq. 14), perturb, keep the safe distance, clamp, repeat.

Plain numpy; whatever records the run is a `Recorder` fed by `simulate`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.spatial import cKDTree

from troop.behaviour import draw_perturbation, safe_distance_shift
from troop.config import ClampAt, PlannerConfig
from troop.planner import contour_angles, contour_costs, unit_vectors
from troop.recorder import Recorder, RunOutcome, StepRecord
from troop.world import Obstacles, Workspace


@dataclass(frozen=True)
class Scenario:
    """Everything fixed for a run: the world and the troop's starts, goals and steps."""

    name: str
    workspace: Workspace
    obstacles: Obstacles
    goals: np.ndarray  # (g, 2) goal points
    starts: np.ndarray  # (m, 2)
    targets: np.ndarray  # (m, 2) each vehicle's own goal point
    vehicle_goal: np.ndarray  # (m,) goal index
    vehicle_group: np.ndarray  # (m,) group index
    steps: np.ndarray  # (m,) lambda_i
    vehicle_radius: float
    safe_distance: float
    goal_tolerance: float | None  # None: no goal stop
    core_radius: float  # in widths v_i
    max_steps: int
    dt: float
    clamp_at: ClampAt

    @property
    def n_vehicles(self) -> int:
        return len(self.starts)


@dataclass(frozen=True)
class TroopState:
    positions: np.ndarray  # (m, 2) pose k
    displacement: np.ndarray  # (m, 2) pose k minus pose k-1 (zero at k = 0)
    headings: np.ndarray  # (m,) the last chosen direction (toward the goal at k = 0)
    arrived: np.ndarray  # (m,) bool
    arrival_step: np.ndarray  # (m,) first k at which the vehicle was within tolerance, -1 if not

    @property
    def predicted(self) -> np.ndarray:
        """Positions predicted for the next pose: last position plus last displacement."""
        return self.positions + self.displacement


@dataclass
class RunSummary:
    steps: int
    arrival_step: np.ndarray
    min_separation: float
    outcome: RunOutcome
    planner_seconds: list[float] = field(default_factory=list)


def initial_state(scenario: Scenario) -> TroopState:
    to_goal = scenario.targets - scenario.starts
    m = scenario.n_vehicles
    state = TroopState(
        positions=scenario.starts.copy(),
        displacement=np.zeros((m, 2)),
        headings=np.arctan2(to_goal[:, 1], to_goal[:, 0]),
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
    chosen: np.ndarray,
    scenario: Scenario,
    planner: PlannerConfig,
    perturbation_rng: np.random.Generator,
) -> TroopState:
    """Move every vehicle that has not arrived one step along its chosen direction (eq. 14)."""
    moving = ~state.arrived
    angles = contour_angles(planner.n_directions)[chosen]
    step = scenario.steps[:, None] * unit_vectors(angles)
    lengths, offsets = draw_perturbation(perturbation_rng, scenario.steps, planner.perturbation)
    if planner.perturbation.enabled:
        step += lengths[:, None] * unit_vectors(angles + offsets)
    positions = state.positions + np.where(moving[:, None], step, 0.0)
    positions = safe_distance_shift(positions, moving, scenario.safe_distance)
    if scenario.clamp_at is ClampAt.end:
        positions = scenario.workspace.clamp(positions)
    return replace(
        state,
        positions=positions,
        displacement=positions - state.positions,
        headings=np.where(moving, angles, state.headings),
    )


def min_separation(positions: np.ndarray) -> float:
    """Smallest distance between two vehicles (inf for a single vehicle)."""
    if len(positions) < 2:
        return float("inf")
    distances, _ = cKDTree(positions).query(positions, k=2)
    return float(distances[:, 1].min())


def simulate(
    scenario: Scenario,
    planner: PlannerConfig,
    perturbation_rng: np.random.Generator,
    recorder: Recorder,
) -> RunSummary:
    """Run to arrival of all vehicles or `max_steps`, feeding `recorder` every pose and decision.

    The recorder is closed whatever happens; an exception or Ctrl-C closes it as incomplete.
    """
    state = initial_state(scenario)
    smallest = float("inf")
    timings: list[float] = []
    k = 0
    try:
        while k < scenario.max_steps and not state.arrived.all():
            if scenario.clamp_at is ClampAt.start:
                state = replace(state, positions=scenario.workspace.clamp(state.positions))
            started = time.perf_counter()
            costs = contour_costs(
                state.positions, state.predicted, scenario.targets, scenario.obstacles, planner
            )
            timings.append(time.perf_counter() - started)
            separation = min_separation(state.positions)
            smallest = min(smallest, separation)
            recorder.record(
                StepRecord(k, state.positions, state.headings, state.arrived, costs, separation)
            )
            state = mark_arrivals(
                advance(state, costs.chosen, scenario, planner, perturbation_rng), scenario, k + 1
            )
            k += 1
        separation = min_separation(state.positions)
        smallest = min(smallest, separation)
        recorder.record(
            StepRecord(k, state.positions, state.headings, state.arrived, None, separation)
        )
    except BaseException as error:
        recorder.close(RunOutcome(complete=False, steps=k, reason=f"{type(error).__name__}"))
        raise
    reason = "all arrived" if state.arrived.all() else "max_steps"
    outcome = RunOutcome(complete=True, steps=k, reason=reason)
    recorder.close(outcome)
    return RunSummary(k, state.arrival_step, smallest, outcome, timings)
