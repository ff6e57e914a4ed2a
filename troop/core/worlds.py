"""Many worlds in one simulation: runs of one config that differ only in their seed.

W worlds of m vehicles each are one flattened troop of R = W m rows (world w's vehicles at
rows w m .. w m + m - 1): every step scores all worlds' contours, moves and separates them with
the same numpy calls. Each world keeps its own random streams (its perturbation draws, in the
single run's shapes and order, only while it runs) and leaves the batch when it ends (all
arrived or max_steps), so every world yields exactly the StepRecords `troop.core.loop.simulate`
yields for it alone (`batchable` says which runs this holds for).

Bit-identity: a row of an M >= 2 matmul is the same whatever M, but a 1-row matmul takes
another BLAS path: the kernel's blocks hold whole worlds, and the worlds with a single peak row are
evaluated as a stack of 1-row matmuls, as their runs alone are (`peaks_by_world`). Sums keep
each run's order (pairs sorted by world, then vehicle).
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np

from troop.config.schema import (
    ClampAt,
    Config,
    ContourPlannerConfig,
    EscapeStrategy,
    ObstacleCombine,
)
from troop.core.behaviour import perturbation_of, safe_distance_shift
from troop.core.geometry import unit_vectors
from troop.core.loop import clamp_at, initial_state
from troop.core.peaks import (
    BLOCK_VALUES,
    EXPONENT_FLOOR,
    contour_basis,
    exponents,
    peaks_on_contour,
)
from troop.core.planners.base import CostTerms, Planner
from troop.core.planners.contour import ContourPlanner, goal_cost, neighbour_pairs
from troop.core.proximity import Proximity
from troop.core.scenario import Scenario
from troop.core.sensing import Perception, close_pairs, exact
from troop.core.space import contour_directions
from troop.core.state import StepRecord, TroopState

DRAWN = 64  # steps of perturbation draws taken from each world's stream at once


def batchable(config: Config, scenario: Scenario, planner: Planner) -> bool:
    """Whether a run of `config` steps here exactly as alone: the contour planner in the plane
    with at least two vehicles (no 1-row goal matmul), full knowledge of static obstacles, no
    escape, and every kernel call of its run alone one block (peaks_on_contour)."""
    if type(planner) is not ContourPlanner or not config.sensing.full or scenario.dims != 2:
        return False
    if config.planner.escape.strategy is not EscapeStrategy.none or scenario.world.moving:
        return False
    m, rows = scenario.n_vehicles, BLOCK_VALUES // planner.config.n_directions
    return m >= 2 and m * max(len(scenario.world.obstacles), m - 1) <= rows


@dataclass(frozen=True)
class Batch:
    """The worlds still running and their troops, rows world-major: (R, ...) arrays."""

    worlds: np.ndarray  # (W,) index of each live world in the scenarios given
    m: int  # vehicles per world
    state: TroopState  # (R, ...) every live world's troop at this pose
    targets: np.ndarray  # (R, D)
    steps: np.ndarray  # (R,) lambda_i
    lower: np.ndarray  # (R, D) each row's workspace
    upper: np.ndarray
    centres: np.ndarray  # (R, n, D) each row's world's obstacles
    widths: np.ndarray  # (R, n)
    weights: np.ndarray  # (R, n)

    def labels(self) -> np.ndarray:
        """(R,) each row's live world, 0 .. W-1."""
        return np.repeat(np.arange(len(self.worlds)), self.m)

    def proximity(self) -> Proximity:
        """The pair searches over this pose, never across worlds."""
        return Proximity(self.state.positions, self.labels())

    def rows(self, w: int) -> slice:
        """The rows of the w-th live world."""
        return slice(w * self.m, (w + 1) * self.m)

    def keep(self, kept: np.ndarray) -> Batch:
        """Only the live worlds where `kept` (W,) is True."""
        rows = np.repeat(kept, self.m)
        return Batch(
            self.worlds[kept],
            self.m,
            state_rows(self.state, rows),
            *(a[rows] for a in (self.targets, self.steps, self.lower, self.upper)),
            *(a[rows] for a in (self.centres, self.widths, self.weights)),
        )


def state_rows(state: TroopState, rows: slice | np.ndarray) -> TroopState:
    """The troop of some rows (a slice: views)."""
    s = state
    return TroopState(
        s.positions[rows], s.displacement[rows], s.headings[rows], s.arrived[rows],
        s.arrival_step[rows],
    )  # fmt: skip


def start_batch(scenarios: Sequence[Scenario]) -> Batch:
    """Pose 0 of every world (`initial_state`, world by world)."""
    m = scenarios[0].n_vehicles
    states = [initial_state(s) for s in scenarios]
    state = TroopState(
        *(np.concatenate([getattr(s, f) for s in states]) for f in TroopState.__dataclass_fields__)
    )

    def rows(values: Sequence[np.ndarray]) -> np.ndarray:
        return np.concatenate([np.broadcast_to(v, (m, *v.shape)) for v in values])

    worlds = [s.world for s in scenarios]
    return Batch(
        np.arange(len(scenarios)),
        m,
        state,
        np.concatenate([s.targets for s in scenarios]),
        np.concatenate([s.steps for s in scenarios]),
        rows([w.workspace.lower for w in worlds]),
        rows([w.workspace.upper for w in worlds]),
        rows([w.obstacles.centres for w in worlds]),
        rows([w.obstacles.widths for w in worlds]),
        rows([w.obstacles.weights for w in worlds]),
    )


def world_chunks(counts: np.ndarray, limit: int) -> list[tuple[int, int]]:
    """(W,) peak rows per world -> [(first, end)] runs of whole worlds with rows, each with at
    most `limit` rows (or one world), greedily from the first; worlds without rows at a run's
    start are left out, those after its last world with rows are in it."""
    chunks: list[tuple[int, int]] = []
    before = np.concatenate([[0], np.cumsum(counts)])  # (W + 1,) rows before world w
    first, worlds = 0, len(counts)
    while first < worlds:
        first = int(np.searchsorted(before, before[first], side="right")) - 1  # rows from here
        if first >= worlds:
            break
        end = int(np.searchsorted(before, before[first] + limit, side="right")) - 1
        chunks.append((first, max(end, first + 1)))
        first = max(end, first + 1)
    return chunks


def peaks_by_world(
    positions: np.ndarray,
    m: int,
    directions: np.ndarray,
    radius: float,
    owner: np.ndarray,
    peaks: np.ndarray,
    widths: np.ndarray,
    weights: np.ndarray,
    combine: ObstacleCombine,
    dtype: type = np.float64,
) -> np.ndarray:
    """`peaks_on_contour` over a flattened troop (owner (K,) sorted rows) -> (R, N), each world's
    rows as its own call gives them: worlds of two rows or more in blocks of whole worlds (their
    matmul rows are those of any M >= 2 matmul; each world's own call is one block), worlds of
    a single peak row together as a stack of 1-row matmuls (the path their own call takes)."""
    counts = np.bincount(owner // m, minlength=len(positions) // m)
    edges = np.concatenate([[0], np.cumsum(counts)])
    multi = np.flatnonzero(np.take(counts > 1, owner // m))  # the rows of worlds of 2 or more
    several = np.where(counts > 1, counts, 0)
    before = np.concatenate([[0], np.cumsum(several)])  # multi rows before each world
    chunks = world_chunks(several, BLOCK_VALUES // len(directions))
    cost = peaks_on_contour(
        positions,
        directions,
        radius,
        np.take(owner, multi),
        np.take(peaks, multi, axis=0),
        np.take(widths, multi),
        np.take(weights, multi),
        combine,
        dtype,
        cuts=np.append(before[[first for first, _ in chunks]], before[-1]),  # whole worlds
    )
    single = edges[np.flatnonzero(counts == 1)]  # the one peak row of each such world
    if len(single):
        affine, lowest = exponents(
            positions, radius, owner[single], peaks[single], widths[single], weights[single]
        )
        z = np.matmul(affine.astype(dtype)[:, None, :], contour_basis(directions, dtype))[:, 0]
        low = lowest < EXPONENT_FLOOR  # as the world's own call: only if its row needs it
        z[low] = np.maximum(z[low], EXPONENT_FLOOR)
        cost[owner[single]] = np.exp(z)  # one peak: its sum and its maximum
    return cost


def obstacle_costs(
    batch: Batch, directions: np.ndarray, config: ContourPlannerConfig
) -> np.ndarray:
    """(R, N) w1 M_p over each world's obstacles, as `contour.obstacle_cost` scores them."""
    positions, r = batch.state.positions, config.contour_radius
    if config.w_obstacle == 0.0:
        return np.zeros((len(positions), len(directions)))
    if config.obstacle_cutoff is None:
        owner, peak = np.nonzero(np.ones(batch.widths.shape, dtype=bool))
    else:
        reach = r + config.obstacle_cutoff * batch.widths
        owner, peak = close_pairs(positions, batch.centres, reach)
    return peaks_by_world(
        positions,
        batch.m,
        directions,
        r,
        owner,
        batch.centres[owner, peak],
        batch.widths[owner, peak],
        config.w_obstacle * batch.weights[owner, peak],
        config.obstacle_combine,
    )


def neighbour_costs(
    batch: Batch, directions: np.ndarray, config: ContourPlannerConfig, proximity: Proximity
) -> np.ndarray:
    """(R, N) w3 times each world's neighbour peaks, as `contour.neighbour_cost` scores them."""
    positions, r = batch.state.positions, config.contour_radius
    if config.w_neighbour == 0.0:
        return np.zeros((len(positions), len(directions)))
    predicted = batch.state.predicted
    reach = r + config.neighbour_cutoff * config.neighbour_width
    pairs = neighbour_pairs(positions, predicted, reach, None, proximity)
    ones = np.ones(len(pairs))
    return peaks_by_world(
        positions,
        batch.m,
        directions,
        r,
        pairs[:, 0],
        predicted[pairs[:, 1]],
        config.neighbour_width * ones,
        config.w_neighbour * ones,
        ObstacleCombine.sum,
        np.float32,
    )


def batch_costs(batch: Batch, config: ContourPlannerConfig, proximity: Proximity) -> CostTerms:
    """Every live world's contour scored (Steps 3-4), as `contour.contour_costs` does."""
    directions = contour_directions(config.n_directions)
    goal = goal_cost(
        batch.state.positions,
        directions,
        config.contour_radius,
        batch.targets,
        config.goal_cost,
        config.w_goal,
    )
    obstacle = obstacle_costs(batch, directions, config)
    neighbour = neighbour_costs(batch, directions, config, proximity)
    composite = goal + obstacle
    composite += neighbour
    return CostTerms(goal, obstacle, neighbour, composite)


class Draws:
    """Every world's perturbation draws U (`behaviour.draw_perturbation`'s (2, m) a step),
    DRAWN steps at a time from its own stream: the same numbers in the same order, as a
    Generator fills (DRAWN, 2, m) as DRAWN calls of (2, m) would (a world that ends leaves
    the rest of its block undrawn by anyone)."""

    def __init__(self, rngs: Sequence[np.random.Generator], m: int) -> None:
        self.rngs, self.m = rngs, m
        self.block = np.empty((len(rngs), DRAWN, 2, m))  # (worlds, DRAWN, 2, m)

    def at(self, k: int, worlds: np.ndarray) -> np.ndarray:
        """(2, W m) the draws of step k of the live `worlds` (W,), world-major columns."""
        if k % DRAWN == 0:
            for w in worlds.tolist():  # a loop over worlds' streams
                self.rngs[w].random(out=self.block[w].reshape(-1, self.m))
        return self.block[worlds, k % DRAWN].transpose(1, 0, 2).reshape(2, -1)


def advance(
    batch: Batch,
    headings: np.ndarray,
    k: int,
    planner: ContourPlanner,
    scenario: Scenario,
    draws: Draws,
    proximity: Proximity,
) -> Batch:
    """`loop.advance` then `loop.mark_arrivals` (pose k + 1) for every live world, each drawing
    its own perturbation; the shift's pair searches start from `proximity`, the pose's."""
    s = batch.state
    moving = ~s.arrived
    step = batch.steps[:, None] * unit_vectors(headings)
    perturbation = planner.perturbation
    extra, offsets = perturbation_of(draws.at(k, batch.worlds), batch.steps, perturbation)
    if perturbation.enabled:
        step += extra[:, None] * unit_vectors(headings + offsets)
    positions = s.positions + np.where(moving[:, None], step, 0.0)
    positions = safe_distance_shift(
        positions, moving, scenario.safe_distance, proximity.moved(positions)
    )
    if clamp_at(scenario, planner) is ClampAt.end:
        positions = np.clip(positions, batch.lower, batch.upper)
    arrived, arrival_step = s.arrived, s.arrival_step
    if scenario.goal_tolerance is not None:
        near = np.linalg.norm(positions - batch.targets, axis=1) <= scenario.goal_tolerance
        arrival_step = np.where(near & ~arrived, k + 1, arrival_step)
        arrived = arrived | near
    state = TroopState(
        positions,
        positions - s.positions,
        np.where(moving, headings, s.headings),
        arrived,
        arrival_step,
    )
    return replace(batch, state=state)


@dataclass(frozen=True)
class WorldsPose:
    """Pose k of the batch: the worlds that ended at it (their last records) and, unless all
    did, the live worlds' troop and costs, split into per-world records only when asked."""

    k: int
    ended: list[tuple[int, StepRecord]]  # (world index, its final StepRecord)
    batch: Batch | None  # the live worlds (None: none left)
    costs: CostTerms | None  # (R, N) each live world's terms at pose k
    separation: np.ndarray  # (W,) each live world's smallest separation
    seconds: float  # planner seconds per live world
    scenarios: Sequence[Scenario]
    seen: Sequence[Perception]

    @property
    def agents(self) -> int:
        """Vehicles planned at this pose, over every live world."""
        return 0 if self.batch is None else len(self.batch.state.positions)

    def records(self) -> list[tuple[int, StepRecord]]:
        """(world index, StepRecord) of every world at pose k, the ended first."""
        batch = self.batch
        if batch is None:
            return self.ended
        live = [
            (w, record(batch, i, self.k, self.costs, float(self.separation[i]), self.seconds,
                       self.scenarios[w], self.seen[w]))
            for i, w in enumerate(batch.worlds.tolist())
        ]  # fmt: skip
        return [*self.ended, *live]


def simulate_worlds(
    scenarios: Sequence[Scenario], planner: ContourPlanner, rngs: Sequence[np.random.Generator]
) -> Iterator[WorldsPose]:
    """`loop.simulate` of every scenario (worlds of one config, `batchable`) with full knowledge
    and its own perturbation stream `rngs[w]`, stepped together: per pose k, the worlds still
    running (`WorldsPose.records`: each world's StepRecord, its final pose included). A step's
    planner seconds are the batch's, shared equally among its worlds."""
    scenario = scenarios[0]  # what the worlds share: the troop's rules and the step limit
    seen = [exact(s.world.obstacles) for s in scenarios]
    batch, k = start_batch(scenarios), 0
    draws = Draws(rngs, batch.m)
    while len(batch.worlds):
        proximity = batch.proximity()
        separation = proximity.smallest()
        arrived = batch.state.arrived.reshape(-1, batch.m).all(axis=1)
        ended = np.asarray(arrived | (k >= scenario.max_steps))
        last = [
            (w, record(batch, i, k, None, float(separation[i]), 0.0, scenarios[w], seen[w]))
            for i, w in enumerate(batch.worlds.tolist())
            if ended[i]
        ]
        batch = batch.keep(~ended) if ended.any() else batch
        if not len(batch.worlds):
            yield WorldsPose(k, last, None, None, separation[:0], 0.0, scenarios, seen)
            return
        started = time.perf_counter()
        clamping = clamp_at(scenario, planner) is ClampAt.start
        if clamping:
            clamped = np.clip(batch.state.positions, batch.lower, batch.upper)
            batch = replace(batch, state=replace(batch.state, positions=clamped))
        if clamping or ended.any():  # one search for the planner and the separation, as the loop
            proximity = batch.proximity()
            separation = proximity.smallest()
        costs = batch_costs(batch, planner.config, proximity)
        headings = planner.contour.headings[costs.chosen]
        seconds = (time.perf_counter() - started) / len(batch.worlds)
        yield WorldsPose(k, last, batch, costs, separation, seconds, scenarios, seen)
        batch = advance(batch, headings, k, planner, scenario, draws, proximity)
        k += 1


def record(
    batch: Batch,
    i: int,
    k: int,
    costs: CostTerms | None,
    separation: float,
    seconds: float,
    scenario: Scenario,
    seen: Perception,
) -> StepRecord:
    """Pose k of the i-th live world, with its rows of the batch's costs (None: its last)."""
    rows = batch.rows(i)
    state = state_rows(batch.state, rows)
    terms = None
    if costs is not None:
        terms = CostTerms(
            costs.goal[rows], costs.obstacle[rows], costs.neighbour[rows], costs.composite[rows]
        )
    return StepRecord(k, state, terms, separation, seconds, scenario.world.obstacles, seen)
