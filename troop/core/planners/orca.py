"""ORCA toward the goal (van den Berg et al. 2011), through RVO2 (`pyrvo`): `planner=orca`.

Vehicle i prefers to head for its goal g_i at its step lambda_i per step (slower within one
step of it, at rest once arrived):
  v_i^pref = (g_i - p_i) / ||g_i - p_i|| * min(lambda_i, ||g_i - p_i||) / dt
and ORCA picks the velocity v_i nearest v_i^pref, ||v_i|| <= lambda_i / dt, inside the half-planes
that keep it clear of every neighbour for tau (each pair shares the avoidance) and of every
obstacle for tau_obst. The loop then moves lambda_i * ||v_i|| dt / lambda_i along v_i.

Every step RVO2 is given each vehicle's position and velocity (its last displacement / dt): the
loop's perturbation, safe-distance rule and clamp move vehicles outside ORCA. Obstacles are
discs of `core` x v_i, each the convex polygon of `obstacle_sides` sides around it
(counter-clockwise, as RVO2 takes them). RVO2 shares its obstacles between all agents, so ORCA
plans with the union of the obstacles the vehicles know. RVO2 cannot remove an obstacle and
builds its obstacle tree in time growing faster than the square of the edges, so the simulator
holds only the obstacles near the troop (`near_discs`) and is rebuilt when that union changes
(moving obstacles: every step) or a vehicle has moved far enough to need others.
Arrays: positions (m, 2), velocities (m, 2), obstacle centres (n, 2).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pyrvo

from troop.config.schema import OrcaPlannerConfig
from troop.core.planners.base import EntryTerms, Plan, TroopRules, decision_metadata
from troop.core.sensing import KnownObstacles, Perception, close_pairs
from troop.core.world import Obstacles

if TYPE_CHECKING:  # troop.core.scenario imports the planners' package
    from troop.core.scenario import Scenario


def preferred_velocities(
    positions: np.ndarray, targets: np.ndarray, steps: np.ndarray, dt: float, arrived: np.ndarray
) -> np.ndarray:
    """(m, 2) v_i^pref: toward the goal at min(lambda_i, distance) / dt; 0 once arrived."""
    to_goal = targets - positions
    distance = np.linalg.norm(to_goal, axis=1)
    speed = np.where(arrived, 0.0, np.minimum(steps, distance) / dt)
    scale = np.divide(speed, distance, out=np.zeros_like(speed), where=distance > 0)
    return to_goal * scale[:, None]


def polygon_vertices(centres: np.ndarray, radii: np.ndarray, sides: int) -> np.ndarray:
    """(n, sides, 2) counter-clockwise vertices of the regular polygons circumscribing the
    discs (n, 2), (n,): vertex k at angle 2 pi k / sides, radius / cos(pi / sides)."""
    angles = np.arange(sides) * (2.0 * np.pi / sides)
    corners = np.stack([np.cos(angles), np.sin(angles)], axis=-1) / np.cos(np.pi / sides)
    return centres[:, None, :] + radii[:, None, None] * corners


def inside_polygons(
    points: np.ndarray, centres: np.ndarray, radii: np.ndarray, sides: int
) -> np.ndarray:
    """(..., 2) points -> (...) bool: inside (or on) any polygon of `polygon_vertices`. A point
    at angle phi and distance d from a centre is inside when d cos(delta) <= radius, delta its
    angle from the normal of its sector's edge (normals at (2k + 1) pi / sides)."""
    offsets = points[..., None, :] - centres  # (..., n, 2)
    distance = np.linalg.norm(offsets, axis=-1)
    sector = 2.0 * np.pi / sides
    phi = np.arctan2(offsets[..., 1], offsets[..., 0])
    delta = np.mod(phi, sector) - sector / 2
    return np.any(distance * np.cos(delta) <= radii, axis=-1)


def known_discs(known: KnownObstacles, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The obstacles any vehicle knows, as discs: centres (n', 2) and radii (n',) of `radius`
    widths. A per-vehicle estimate (centre or width) is the mean over the vehicles that know it."""
    holders = np.ones((1, len(known.weights)), dtype=bool) if known.known is None else known.known
    columns = np.flatnonzero(holders.any(axis=0))
    mask = holders[:, columns]
    c, w = known.centres, known.widths
    centres = c[columns] if c.ndim == 2 else knowers_mean(c[:, columns], mask)
    widths = w[columns] if w.ndim == 1 else knowers_mean(w[:, columns], mask)
    return centres, radius * widths


def knowers_mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(m, n', ...) each vehicle's values -> (n', ...) their mean over the vehicles of the
    (m, n') mask (every obstacle has one)."""
    weights = mask.reshape(mask.shape + (1,) * (values.ndim - 2))
    return np.sum(values * weights, axis=0) / np.sum(weights, axis=0)


def near_discs(
    positions: np.ndarray, centres: np.ndarray, radii: np.ndarray, sides: int, reach: float
) -> np.ndarray:
    """(n,) bool: the discs whose polygon (circumradius radius / cos(pi / sides)) comes within
    2 reach of a vehicle. RVO2 considers an obstacle's edges within reach = tau_obst v_max + r
    of an agent: these are all it can consider until some vehicle has moved reach."""
    circumradii = radii / np.cos(np.pi / sides)
    _, peak = close_pairs(positions, centres, circumradii + 2.0 * reach)
    near = np.zeros(len(centres), dtype=bool)
    near[peak] = True
    return near


class RvoTroop:
    """One RVO2 simulator: the troop as agents (in vehicle order), the obstacles near it as
    polygons, built for the troop's obstacles and the vehicles' positions at one step."""

    def __init__(
        self,
        config: OrcaPlannerConfig,
        dt: float,
        positions: np.ndarray,
        velocities: np.ndarray,
        max_speeds: np.ndarray,
        discs: tuple[np.ndarray, np.ndarray],
    ) -> None:
        c = config
        self.reach = c.time_horizon_obstacles * float(np.max(max_speeds, initial=0.0)) + c.radius
        self.anchor, self.discs = positions, discs  # what it was built for
        centres, radii = discs
        near = near_discs(positions, centres, radii, c.obstacle_sides, self.reach)
        self.simulator = pyrvo.RVOSimulator()
        self.simulator.set_time_step(dt)
        for polygon in polygon_vertices(centres[near], radii[near], c.obstacle_sides).tolist():
            self.simulator.add_obstacle(polygon)
        self.simulator.process_obstacles()
        horizons = (c.time_horizon, c.time_horizon_obstacles)
        rows = zip(positions.tolist(), velocities.tolist(), max_speeds.tolist(), strict=True)
        for p, v, vmax in rows:
            self.simulator.add_agent(
                p, c.neighbour_distance, c.max_neighbours, *horizons, c.radius, vmax, v
            )
        self.max_speeds = max_speeds

    def serves(self, positions: np.ndarray, discs: tuple[np.ndarray, np.ndarray]) -> bool:
        """It holds every obstacle RVO2 considers now: the troop's obstacles are those it was
        built for and no vehicle has moved `reach` since (speed limits only fall: arrivals)."""
        if len(positions) != len(self.anchor):
            return False
        same = all(np.array_equal(a, b) for a, b in zip(self.discs, discs, strict=True))
        moved = np.einsum("ij,ij->i", positions - self.anchor, positions - self.anchor)
        return same and bool(np.all(moved < self.reach**2))

    def velocities(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        preferred: np.ndarray,
        max_speeds: np.ndarray,
    ) -> np.ndarray:
        """One ORCA step from these positions, velocities and preferred velocities (m, 2)
        under the speed limits (m,) -> the chosen velocities (m, 2)."""
        sim = self.simulator
        for i in np.flatnonzero(max_speeds != self.max_speeds).tolist():
            sim.set_agent_max_speed(i, float(max_speeds[i]))
        self.max_speeds = max_speeds
        rows = zip(positions.tolist(), velocities.tolist(), preferred.tolist(), strict=True)
        for i, (p, v, w) in enumerate(rows):
            sim.set_agent_position(i, p)
            sim.set_agent_velocity(i, v)
            sim.set_agent_pref_velocity(i, w)
        sim.do_step()
        get = sim.get_agent_velocity
        return np.array([get(i).to_tuple() for i in range(len(positions))]).reshape(-1, 2)


class OrcaPlanner(TroopRules):
    """ORCA for the whole troop, with the scenario's safe-distance rule and clamp."""

    contour = None  # not a sampling planner: the decision entries are (vx, vy)

    def __init__(self, config: OrcaPlannerConfig, scenario: Scenario) -> None:
        self.config = config
        self.perturbation = config.perturbation
        self.steps = scenario.steps  # (m,) lambda_i
        self.dt = scenario.dt
        self.troop: RvoTroop | None = None  # built at the first step

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        arrived: np.ndarray,
        perception: Perception,
    ) -> Plan:
        velocities = (predicted - positions) / self.dt  # the last displacement / dt
        preferred = preferred_velocities(positions, targets, self.steps, self.dt, arrived)
        max_speeds = np.where(arrived, 0.0, self.steps / self.dt)
        troop = self.simulator(positions, velocities, max_speeds, perception.obstacles)
        chosen = troop.velocities(positions, velocities, preferred, max_speeds)
        speed = np.linalg.norm(chosen, axis=1)
        along = np.where(speed[:, None] > 0, chosen, preferred)
        costs = EntryTerms(preferred, np.zeros_like(chosen), chosen - preferred, chosen)
        return Plan(
            np.arctan2(along[:, 1], along[:, 0]),
            costs,
            np.clip(speed * self.dt / self.steps, 0.0, 1.0),
        )

    def simulator(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        max_speeds: np.ndarray,
        known: KnownObstacles,
    ) -> RvoTroop:
        """The run's RVO2 simulator, rebuilt when it no longer serves (`RvoTroop.serves`):
        RVO2 cannot remove an obstacle."""
        discs = known_discs(known, self.config.core)
        if self.troop is None or not self.troop.serves(positions, discs):
            self.troop = RvoTroop(self.config, self.dt, positions, velocities, max_speeds, discs)
        return self.troop

    def obstacle_field(self, points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
        """1 inside an obstacle's polygon, else 0, at (..., 2) points (what ORCA avoids)."""
        radii = self.config.core * obstacles.widths
        inside = inside_polygons(points, obstacles.centres, radii, self.config.obstacle_sides)
        return inside.astype(float)

    def log_metadata(self) -> dict[str, Any]:
        """The decision entries and ORCA's parameters (troop.world)."""
        c = self.config
        return {
            "decision": decision_metadata("velocity"),
            "radius": c.radius,
            "neighbour_distance": c.neighbour_distance,
            "max_neighbours": c.max_neighbours,
            "time_horizon": c.time_horizon,
            "time_horizon_obstacles": c.time_horizon_obstacles,
            "core": c.core,
            "obstacle_sides": c.obstacle_sides,
            "preferred_velocity": "toward the goal at min(lambda_i, distance) / dt, 0 arrived",
            "obstacles": "the union of those the vehicles know (RVO2 shares them)",
        }
