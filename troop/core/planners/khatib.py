"""Khatib's (1986) artificial potential field, descended by gradient steps: `planner=khatib`.

Each vehicle i at x with goal g descends U = U_att + U_obs + U_nbr by one step lambda_i along
-grad U (the heading atan2 of -grad U; where grad U = 0, toward the goal):
  U_att = 1/2 k_att d^2                       for d = ||x - g|| <= d* (switch_distance),
          k_att d* d - 1/2 k_att d*^2         beyond (conic: continuous, C1);
  FIRAS of a disc of centre c and radius R, rho = ||x - c|| - R:
  U_rep = 1/2 eta (1/rho - 1/rho_0)^2 for rho < rho_0, else 0;
  grad U_rep = -eta (1/rho - 1/rho_0) / rho^2 (x - c) / ||x - c||.
U_obs sums the FIRAS of the obstacles vehicle i knows (discs of radius core x v_i at the centres
it estimates; their weights c_i play no part), U_nbr that of the vehicles it sees, as discs of
radius `vehicle_clearance` at their predicted positions q_j (as the contour planner scores
them), with their own eta and rho_0. rho is floored at RHO_FLOOR rho_0: inside a disc (or at its
edge) the push is finite and keeps pointing away from the centre (the gradient of FIRAS at the
floor, not of the floored, flat U; none at the centre itself). With goal_power n > 0, U_obs is
multiplied by ||x - g||^n (Ge & Cui 2000: the repulsion fades at the goal, GNRON).

The decision data are each term's [U, dU/dx, dU/dy] at the pose (decision kind "potential").
Arrays: positions (m, 2), pairs (K,), terms (m, 3).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from troop.config.schema import KhatibPlannerConfig
from troop.core.planners.base import Contour, EntryTerms, Plan, TroopRules, decision_metadata
from troop.core.planners.contour import neighbour_pairs
from troop.core.sensing import Perception, close_pairs
from troop.core.world import Obstacles

RHO_FLOOR = 0.01  # rho >= this x rho_0: U at most 1/2 eta (99 / rho_0)^2 inside a disc
FIELD_RHO = 0.25  # the logged map is capped at one obstacle's U at rho = this x rho_0
TINY = 1e-12  # distances below this have no direction (a vehicle at a centre or at its goal)


def attractive(
    positions: np.ndarray, targets: np.ndarray, k_att: float, switch: float
) -> np.ndarray:
    """(m, 3) [U_att, grad U_att]: quadratic within d* of the goal, conic beyond."""
    gap = positions - targets
    d = np.sqrt(np.einsum("ij,ij->i", gap, gap))
    near = d <= switch
    potential = np.where(near, 0.5 * k_att * d**2, k_att * switch * (d - 0.5 * switch))
    slope = np.where(near, k_att, k_att * switch / np.maximum(d, TINY))  # |grad| / d
    return np.column_stack([potential, slope[:, None] * gap])


def firas(gaps: np.ndarray, radii: np.ndarray, eta: float, rho_0: float) -> np.ndarray:
    """(K, 3) [U_rep, grad U_rep] of discs of radius R (K,) at offsets x - c (K, 2)."""
    distance = np.sqrt(np.einsum("kd,kd->k", gaps, gaps))
    rho = np.maximum(distance - radii, RHO_FLOOR * rho_0)
    excess = np.where(rho < rho_0, 1.0 / rho - 1.0 / rho_0, 0.0)
    outward = gaps / np.maximum(distance, TINY)[:, None]
    return np.column_stack([0.5 * eta * excess**2, (-eta * excess / rho**2)[:, None] * outward])


def per_vehicle(owner: np.ndarray, values: np.ndarray, m: int) -> np.ndarray:
    """Sum (K, 3) pair values over their owners (K,) -> (m, 3)."""
    return np.column_stack([np.bincount(owner, column, m) for column in values.T])


def obstacle_term(
    positions: np.ndarray, perception: Perception, config: KhatibPlannerConfig
) -> np.ndarray:
    """(m, 3) FIRAS of the obstacles each vehicle knows, within rho_0 of their discs."""
    m = len(positions)
    if config.eta == 0.0:
        return np.zeros((m, 3))
    known = perception.obstacles
    owner, peak = known.within(positions, config.rho_0, config.core)
    centres, widths, _ = known.peaks(owner, peak)
    pairs = firas(positions[owner] - centres, config.core * widths, config.eta, config.rho_0)
    return per_vehicle(owner, pairs, m)


def goal_weighted(
    term: np.ndarray, positions: np.ndarray, targets: np.ndarray, n: float
) -> np.ndarray:
    """(m, 3) [U d^n, grad U d^n + n U d^(n-2) (x - g)], d = ||x - g|| (Ge & Cui's GNRON fix)."""
    if n == 0.0:
        return term
    gap = positions - targets
    d = np.maximum(np.sqrt(np.einsum("ij,ij->i", gap, gap)), TINY)
    potential = term[:, 0] * d**n
    gradient = term[:, 1:] * (d**n)[:, None] + (n * term[:, 0] * d ** (n - 2))[:, None] * gap
    return np.column_stack([potential, gradient])


def neighbour_term(
    positions: np.ndarray,
    predicted: np.ndarray,
    perception: Perception,
    config: KhatibPlannerConfig,
) -> np.ndarray:
    """(m, 3) FIRAS of the other vehicles each one sees, discs at their predicted positions."""
    m = len(positions)
    if config.eta_neighbour == 0.0 or m < 2:
        return np.zeros((m, 3))
    reach = config.vehicle_clearance + config.rho_0_neighbour
    pairs = neighbour_pairs(
        positions, predicted, reach, perception.neighbour_range, perception.proximity
    )
    i, j = pairs[:, 0], pairs[:, 1]
    values = firas(
        positions[i] - predicted[j],
        np.full(len(pairs), config.vehicle_clearance),
        config.eta_neighbour,
        config.rho_0_neighbour,
    )
    return per_vehicle(i, values, m)


def potential_terms(
    positions: np.ndarray,
    predicted: np.ndarray,
    targets: np.ndarray,
    perception: Perception,
    config: KhatibPlannerConfig,
) -> EntryTerms:
    """Every vehicle's [U, dU/dx, dU/dy] per term at its pose, and their sum."""
    goal = attractive(positions, targets, config.k_att, config.switch_distance)
    obstacle = goal_weighted(
        obstacle_term(positions, perception, config), positions, targets, config.goal_power
    )
    neighbour = neighbour_term(positions, predicted, perception, config)
    return EntryTerms(goal, obstacle, neighbour, goal + obstacle + neighbour)


def descent_headings(terms: EntryTerms, positions: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(m,) the angle of -grad U; toward the goal where the gradient vanishes."""
    descent = -terms.composite[:, 1:]
    flat = np.einsum("ij,ij->i", descent, descent) == 0.0
    descent[flat] = (targets - positions)[flat]
    return np.arctan2(descent[:, 1], descent[:, 0])


class KhatibPlanner(TroopRules):
    """Gradient descent on Khatib's potential for the whole troop; the scenario's Step 10 and
    clamp (TroopRules)."""

    def __init__(self, config: KhatibPlannerConfig) -> None:
        self.config = config
        self.contour: Contour | None = None  # not a sampling planner: entries are potentials
        self.perturbation = config.perturbation

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        arrived: np.ndarray,
        perception: Perception,
    ) -> Plan:
        terms = potential_terms(positions, predicted, targets, perception, self.config)
        return Plan(descent_headings(terms, positions, targets), terms)

    def log_metadata(self) -> dict[str, Any]:
        """The parameters a reader needs to recompute the logged potentials (troop.world)."""
        c = self.config
        return {
            "decision": decision_metadata("potential"),
            "k_att": c.k_att,
            "switch_distance": c.switch_distance,
            "eta": c.eta,
            "rho_0": c.rho_0,
            "core": c.core,
            "eta_neighbour": c.eta_neighbour,
            "rho_0_neighbour": c.rho_0_neighbour,
            "vehicle_clearance": c.vehicle_clearance,
            "goal_power": c.goal_power,
            "rho_floor": RHO_FLOOR * c.rho_0,
            "neighbour_prediction": "last position plus last displacement",
            "obstacle_field": f"FIRAS sum, capped at U(rho = {FIELD_RHO} rho_0)",
        }

    def obstacle_field(self, points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
        """The obstacles' FIRAS summed at (..., 2) points -> (...), capped at one obstacle's U
        at rho = FIELD_RHO rho_0 so that the map stays readable (without the goal factor)."""
        c = self.config
        flat = points.reshape(-1, points.shape[-1])
        owner, peak = close_pairs(flat, obstacles.centres, c.rho_0 + c.core * obstacles.widths)
        radii = c.core * obstacles.widths[peak]
        pairs = firas(flat[owner] - obstacles.centres[peak], radii, c.eta, c.rho_0)
        cap = 0.5 * c.eta * ((1.0 / FIELD_RHO - 1.0) / c.rho_0) ** 2
        field = np.minimum(np.bincount(owner, pairs[:, 0], len(flat)), cap)
        return field.reshape(points.shape[:-1])
