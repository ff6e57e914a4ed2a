"""Escape from local minima: a wrapper around any planner (`planner/escape`).

A vehicle is stuck at pose k when it is away from its goal and d_(k-W) - d_k < min_progress,
d its distance to the goal and W the window; away: not arrived and farther than `goal_zone`
from it (an arrived vehicle is never stuck). Its history restarts while it escapes.

- `virtual_obstacle` (Park & Lee 2003): a stuck vehicle drops a repulsive peak, weight c_v and
  width v_v, at its position into its own map: from then on it plans with the obstacles it knows
  and its own virtual peaks (no other vehicle, nor the world, the judge or the log sees them).
- `random_walk` (Barraquand & Latombe 1991): a stuck vehicle heads along a bounded random walk
  for L steps at its full step lambda_i: the first heading ~ U[0, 2 pi), then each step turns by
  U[-max_turn, max_turn] from the last (both drawn for every vehicle every step). A step of the
  walk that could end in the core of an obstacle the vehicle knows (within core_radius v_j plus
  the perturbation's largest length f max lambda_i of its centre) takes the planner's heading.

The inner planner's decision data (its costs) are passed through unchanged.
Arrays: positions (m, D), per-vehicle values (m,), the history (W, m), V virtual peaks.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Protocol

import numpy as np

from troop.config.schema import EscapeConfig, EscapeStrategy, PerturbationConfig
from troop.core.geometry import unit_vectors
from troop.core.planners.base import Plan, Planner, Wrapped
from troop.core.scenario import Scenario
from troop.core.sensing import KnownObstacles, Perception
from troop.core.world import Obstacles

Pose = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # positions, predicted, targets
# (m, D) and arrived (m,): the first arguments of Planner.plan


class StuckTest:
    """The last W goal distances of every vehicle, in a ring buffer (W, m)."""

    def __init__(self, window: int, min_progress: float, n_vehicles: int) -> None:
        self.min_progress = min_progress
        self.history = np.zeros((window, n_vehicles))  # d at poses k-W..k-1, slot k mod W
        self.held = np.zeros(n_vehicles, dtype=int)  # distances held since the last restart
        self.k = 0

    def update(self, distance: np.ndarray, away: np.ndarray) -> np.ndarray:
        """(m,) goal distances at pose k, (m,) away from the goal -> (m,) stuck at pose k."""
        window = len(self.history)
        slot = self.k % window
        gained = self.history[slot] - distance  # d_(k-W) - d_k
        stuck = away & (self.held >= window) & (gained < self.min_progress)
        self.history[slot] = distance
        self.held = np.minimum(self.held + 1, window)
        self.k += 1
        return stuck

    def restart(self, vehicles: np.ndarray) -> None:
        """(m,) bool: forget these vehicles' history (W new distances before the next test)."""
        self.held[vehicles] = 0


class Strategy(Protocol):
    def plan(
        self, stuck: np.ndarray, inner: Planner, pose: Pose, seen: Perception
    ) -> tuple[Plan, np.ndarray]:
        """The (m,) `stuck` vehicles start escaping; `inner` plans at `pose` (positions,
        predicted, targets, arrived) from `seen` -> the plan and (m,) who is escaping."""
        ...


def with_peaks(
    known: KnownObstacles, n_vehicles: int, owner: np.ndarray, peaks: Obstacles
) -> KnownObstacles:
    """`known` and V more `peaks`, each known to its `owner` (V,) alone: the known set becomes
    (m, n + V); per-vehicle centres (m, n, D) and widths (m, n) gain V columns."""
    m, v = n_vehicles, len(owner)
    if v == 0:
        return known
    mine = np.zeros((m, v), dtype=bool)
    mine[owner, np.arange(v)] = True
    held = np.ones((m, len(known.weights)), dtype=bool) if known.known is None else known.known
    centres, widths = peaks.centres, peaks.widths
    if known.centres.ndim == 3:
        centres = np.broadcast_to(centres, (m, *centres.shape))
    if known.widths.ndim == 2:
        widths = np.broadcast_to(widths, (m, v))
    return KnownObstacles(
        np.concatenate([held, mine], axis=1),
        np.concatenate([known.centres, centres], axis=-2),
        np.concatenate([known.widths, widths], axis=-1),
        np.concatenate([known.weights, peaks.weights]),
    )


class VirtualObstacles:
    """Park & Lee (2003): every vehicle's own virtual peaks, dropped where it was stuck."""

    def __init__(self, config: EscapeConfig, dims: int) -> None:
        self.weight, self.width = config.obstacle_weight, config.obstacle_width  # c_v, v_v
        self.owner = np.empty(0, dtype=np.intp)  # (V,) the vehicle that dropped each peak
        self.centres = np.empty((0, dims))  # (V, D) where it was

    def plan(
        self, stuck: np.ndarray, inner: Planner, pose: Pose, seen: Perception
    ) -> tuple[Plan, np.ndarray]:
        positions = pose[0]
        self.owner = np.concatenate([self.owner, np.flatnonzero(stuck)])
        self.centres = np.concatenate([self.centres, positions[stuck]])
        v = len(self.owner)
        peaks = Obstacles(self.centres, np.full(v, self.weight), np.full(v, self.width))
        known = with_peaks(seen.obstacles, len(positions), self.owner, peaks)
        return inner.plan(*pose, replace(seen, obstacles=known)), stuck


class RandomWalk:
    """Barraquand & Latombe (1991): a bounded random walk of L steps from where it was stuck,
    never into the core of an obstacle the vehicle knows, even perturbed (such a step takes the
    planner's heading)."""

    def __init__(
        self,
        config: EscapeConfig,
        scenario: Scenario,
        perturbation: PerturbationConfig,
        rng: np.random.Generator,
    ) -> None:
        self.length, self.max_turn, self.rng = config.walk_steps, config.max_turn, rng
        self.steps, self.core = scenario.steps, scenario.core_radius  # lambda_i, in widths
        largest = perturbation.fraction * float(np.max(scenario.steps))
        self.margin = largest if perturbation.enabled else 0.0  # the perturbation's f lambda
        self.left = np.zeros(scenario.n_vehicles, dtype=int)  # steps of its walk still to go
        self.heading = np.zeros(scenario.n_vehicles)  # its walk's last heading

    def walk(self, start: np.ndarray) -> np.ndarray:
        """(m,) bool: these vehicles start a walk -> (m,) walking this step (self.heading)."""
        u = self.rng.random((2, len(start)))  # for every vehicle, walking or not
        turned = self.heading + self.max_turn * (2.0 * u[1] - 1.0)
        self.heading = np.mod(np.where(start, 2.0 * np.pi * u[0], turned), 2.0 * np.pi)
        self.left = np.where(start, self.length, self.left)
        walking = self.left > 0
        self.left -= walking
        return walking

    def into_core(self, positions: np.ndarray, known: KnownObstacles) -> np.ndarray:
        """(m,) a step lambda_i along the walk's heading ends within core_radius v_j of a known
        obstacle's centre, or within the perturbation's largest length of that."""
        ends = positions + self.steps[:, None] * unit_vectors(self.heading)
        owner, _ = known.within(ends, self.margin, self.core)  # < margin + core_radius v_j
        inside = np.zeros(len(positions), dtype=bool)
        inside[owner] = True
        return inside

    def plan(
        self, stuck: np.ndarray, inner: Planner, pose: Pose, seen: Perception
    ) -> tuple[Plan, np.ndarray]:
        plan = inner.plan(*pose, seen)
        walking = self.walk(stuck)
        free = walking & ~self.into_core(pose[0], seen.obstacles)
        speeds = None if plan.speeds is None else np.where(free, 1.0, plan.speeds)
        headings = np.where(free, self.heading, plan.headings)
        return replace(plan, headings=headings, speeds=speeds), walking


class Escape(Wrapped):
    """`inner`, with every vehicle stuck in a local minimum escaping by `strategy`. It holds
    the run's history: one per run (`with_escape`)."""

    def __init__(self, inner: Planner, config: EscapeConfig, strategy: Strategy, m: int) -> None:
        super().__init__(inner)
        self.config, self.strategy = config, strategy
        self.test = StuckTest(config.window, config.min_progress, m)

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        arrived: np.ndarray,
        perception: Perception,
    ) -> Plan:
        distance = np.linalg.norm(positions - targets, axis=1)
        stuck = self.test.update(distance, ~arrived & (distance > self.config.goal_zone))
        pose = (positions, predicted, targets, arrived)
        plan, escaping = self.strategy.plan(stuck, self.inner, pose, perception)
        self.test.restart(escaping)
        return plan

    def log_metadata(self) -> dict[str, Any]:
        """The inner planner's (its obstacle_field too: the true map, no virtual peak), and
        the escape's."""
        return self.inner.log_metadata() | escape_metadata(self.config)


def escape_metadata(config: EscapeConfig) -> dict[str, Any]:
    """troop.world's `escape` entry (none without escape): the strategy and its parameters."""
    if config.strategy is EscapeStrategy.none:
        return {}
    own = {
        EscapeStrategy.virtual_obstacle: ("obstacle_weight", "obstacle_width"),
        EscapeStrategy.random_walk: ("walk_steps", "max_turn"),
    }[config.strategy]
    keys = ("window", "min_progress", "goal_zone", *own)
    return {"escape": {"strategy": config.strategy.value} | {k: getattr(config, k) for k in keys}}


def with_escape(
    planner: Planner, config: EscapeConfig, scenario: Scenario, rng: np.random.Generator
) -> Planner:
    """`planner` escaping local minima as `config` says (itself with strategy none), for one
    run of `scenario`; `rng` is the run's `escape` stream."""
    if config.strategy is EscapeStrategy.none:
        return planner
    m, dims = scenario.starts.shape
    strategy: Strategy
    if config.strategy is EscapeStrategy.virtual_obstacle:
        strategy = VirtualObstacles(config, dims)
    else:
        strategy = RandomWalk(config, scenario, planner.perturbation, rng)
    return Escape(planner, config, strategy, m)
