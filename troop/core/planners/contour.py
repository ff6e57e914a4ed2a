"""The sampled-contour planner (Section 4.1, Steps 1-5): `planner=paper` and `planner=passino`.

Each vehicle i scores N points x_im = p_i + r u_m, u_m = [cos theta_m, sin theta_m] with
theta_m = m 2 pi / N (in 3-D: N directions of a Fibonacci lattice on the sphere), with
  J_im = w1 M_p(x_im) + w2 g(x_im) + w3 sum_j exp(-||x_im - q_j||^2 / s^2)
(obstacles, goal, neighbours at their predicted positions q_j) and steps toward argmin_m J_im.
Each vehicle scores the obstacles it knows, at the centres it estimates, and the neighbours it
sees (`troop.core.sensing`). Arrays: positions (m, D), costs (m, N).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from troop.config.schema import (
    ContourPlannerConfig,
    GoalCost,
    ObstacleCombine,
    Precision,
    SampledPlannerConfig,
)
from troop.core.geometry import matmul_rows, squared_norms
from troop.core.peaks import contour_basis, peaks_on_contour
from troop.core.planners.base import Contour, CostTerms, Plan, TroopRules
from troop.core.proximity import Proximity
from troop.core.sensing import KnownObstacles, Perception
from troop.core.space import contour_directions, contour_headings
from troop.core.world import Obstacles, obstacle_map


def goal_cost(
    positions: np.ndarray,
    directions: np.ndarray,
    radius: float,
    targets: np.ndarray,
    kind: GoalCost,
    weight: float = 1.0,
    dtype: type = np.float64,
) -> np.ndarray:
    """(m, N) weight times the distance (paper) or squared distance (Passino) to the goal.

    ||p + r u - g||^2 = ||p - g||^2 + r^2 + 2 r (p - g).u; the weight is folded into the
    coefficients (w^2 under the root for the distance), so there is no pass to apply it. In
    float32 the coefficients a are rounded (2^-24 each) and the three-term sum twice, so the
    squared distance is within 2^-22 (|a_0| + |a_1| + |a_2|) <= 2^-22 (||d|| + r)^2 of its
    float64 value, and the distance within 2^-23 (||d|| + r)^2 / g + 2^-24 g.
    """
    d = positions - targets
    dims = d.shape[1]
    affine = np.empty((len(d), dims + 1))  # squared = [2r d..., |d|^2 + r^2] @ [u; 1]
    affine[:, :dims] = 2.0 * radius * d
    affine[:, dims] = np.einsum("ij,ij->i", d, d) + radius**2
    affine *= weight if kind is GoalCost.squared else weight**2
    cost = matmul_rows(affine.astype(dtype, copy=False), contour_basis(directions, dtype))
    np.maximum(cost, 0.0, out=cost)
    return cost if kind is GoalCost.squared else np.sqrt(cost, out=cost)


def obstacle_cost(
    positions: np.ndarray,
    directions: np.ndarray,
    radius: float,
    known: KnownObstacles,
    combine: ObstacleCombine,
    cutoff: float | None,
    weight: float = 1.0,
    dtype: type = np.float64,
) -> np.ndarray:
    """(m, N) weight times M_p (eq. 12) at every contour point (w c_i as each peak's weight),
    over the obstacles each vehicle knows, at the centres it estimates (in `dtype`).

    With a cutoff, an obstacle whose centre is farther than radius + cutoff * v_i from p_i is left
    out; each one left out is below c_i exp(-cutoff^2) at every contour point.
    """
    if weight == 0.0:
        return np.zeros((len(positions), len(directions)), dtype)
    owner, peak = known.within(positions, radius, cutoff)
    centres, widths, weights = known.peaks(owner, peak)
    return peaks_on_contour(
        positions, directions, radius, owner, centres, widths, weight * weights, combine, dtype
    )


def neighbour_pairs(
    positions: np.ndarray,
    predicted: np.ndarray,
    reach: float,
    seen: float | None = None,
    proximity: Proximity | None = None,
) -> np.ndarray:
    """(K, 2) pairs (i, j), i != j, with ||p_i - q_j|| < reach, sorted by i then j; with `seen`,
    only those with ||p_i - p_j|| <= seen (i sees j now); never across worlds (`proximity`, over
    these positions; None: one world).

    Candidates are the pairs within reach plus the largest step ||q_j - p_j|| now, then filtered
    exactly.
    """
    proximity = Proximity(positions) if proximity is None else proximity
    widest = np.sqrt(np.max(squared_norms(predicted - positions)))
    ij = proximity.pairs(reach + widest, both=True)
    mine = np.take(positions, ij[:, 0], axis=0)  # take: a gather of rows, faster than [ij]
    near = squared_norms(mine - np.take(predicted, ij[:, 1], axis=0)) < reach**2
    if seen is not None:
        mine -= np.take(positions, ij[:, 1], axis=0)
        near &= squared_norms(mine) <= seen**2
    return np.compress(near, ij, axis=0)  # compress: faster than ij[near]


def neighbour_cost(
    positions: np.ndarray,
    predicted: np.ndarray,
    directions: np.ndarray,
    radius: float,
    width: float,
    cutoff: float,
    weight: float = 1.0,
    seen: float | None = None,
    proximity: Proximity | None = None,
) -> np.ndarray:
    """(m, N) weight times the sum over other vehicles j of exp(-||x_im - q_j||^2 / width^2)
    (with `seen`, over those within that distance of vehicle i: `sensing.neighbour_range`; never
    across worlds: `proximity`).

    Peaks whose centre is farther than radius + cutoff * width from p_i are left out; each one
    left out is below exp(-cutoff^2) at every contour point. Evaluated in float32 (the log keeps
    float32 too): a kept peak's coefficients sum to at most ((1 + sqrt D) radius / width +
    cutoff)^2 (`peaks_on_contour`; the D slopes' |d_j| sum to at most sqrt D ||d||), so its
    relative error is below that plus one, times 2^-22 (1.9e-5 for the defaults in the plane,
    2.2e-5 in 3-D).
    """
    if weight == 0.0:
        return np.zeros((len(positions), len(directions)))
    pairs = neighbour_pairs(positions, predicted, radius + cutoff * width, seen, proximity)
    ones = np.ones(len(pairs))
    return peaks_on_contour(
        positions,
        directions,
        radius,
        pairs[:, 0],
        np.take(predicted, pairs[:, 1], axis=0),
        width * ones,
        weight * ones,
        ObstacleCombine.sum,
        np.float32,
    )


def goal_and_obstacle_costs(
    positions: np.ndarray,
    targets: np.ndarray,
    perception: Perception,
    planner: SampledPlannerConfig,
    dtype: type = np.float64,
) -> tuple[np.ndarray, np.ndarray]:
    """(m, N) w2 g and w1 M_p on every vehicle's contour (Step 3), over what it knows."""
    directions = contour_directions(planner.n_directions, positions.shape[1])
    r = planner.contour_radius
    goal = goal_cost(positions, directions, r, targets, planner.goal_cost, planner.w_goal, dtype)
    obstacle = obstacle_cost(
        positions,
        directions,
        r,
        perception.obstacles,
        planner.obstacle_combine,
        planner.obstacle_cutoff,
        planner.w_obstacle,
        dtype,
    )
    return goal, obstacle


def contour_costs(
    positions: np.ndarray,
    predicted: np.ndarray,
    targets: np.ndarray,
    perception: Perception,
    planner: ContourPlannerConfig,
) -> CostTerms:
    """Score every vehicle's contour (Steps 3-4): the weighted terms and their sum, in the
    planner's precision (the neighbour term in float32 either way)."""
    dtype = np.float32 if planner.precision is Precision.float32 else np.float64
    goal, obstacle = goal_and_obstacle_costs(positions, targets, perception, planner, dtype)
    directions = contour_directions(planner.n_directions, positions.shape[1])
    r = planner.contour_radius
    neighbour = neighbour_cost(
        positions,
        predicted,
        directions,
        r,
        planner.neighbour_width,
        planner.neighbour_cutoff,
        planner.w_neighbour,
        perception.neighbour_range,
        perception.proximity,
    )
    composite = goal + obstacle
    composite += neighbour
    return CostTerms(goal, obstacle, neighbour, composite)


def contour_metadata(contour: Contour) -> dict[str, Any]:
    """troop.world's contour: `contour_angles` theta_m in the plane, `contour_directions` (N
    [x, y, z]) in 3-D."""
    if contour.headings.ndim == 1:
        return {"contour_angles": contour.headings.tolist()}
    return {"contour_directions": contour.headings.tolist()}


def scoring_metadata(contour: Contour, planner: SampledPlannerConfig) -> dict[str, Any]:
    """The contour and the goal and obstacle terms' parameters, as troop.world holds them."""
    return {
        **contour_metadata(contour),
        "contour_radius": planner.contour_radius,
        "w_obstacle": planner.w_obstacle,
        "obstacle_combine": planner.obstacle_combine.value,
        "obstacle_cutoff": planner.obstacle_cutoff,
        "w_goal": planner.w_goal,
        "goal_cost": planner.goal_cost.value,
    }


class ContourPlanner(TroopRules):
    """Steps 1-5 for the whole troop: score the contour, head for its cheapest point."""

    def __init__(self, config: ContourPlannerConfig, dims: int) -> None:
        self.config = config
        self.contour = Contour(contour_headings(config.n_directions, dims), config.contour_radius)
        self.perturbation = config.perturbation

    def plan(
        self,
        positions: np.ndarray,
        predicted: np.ndarray,
        targets: np.ndarray,
        arrived: np.ndarray,
        perception: Perception,
    ) -> Plan:
        costs = contour_costs(positions, predicted, targets, perception, self.config)
        return Plan(self.contour.headings[costs.chosen], costs)

    def log_metadata(self) -> dict[str, Any]:
        """The parameters a reader needs to recompute the logged cost vectors (troop.world)."""
        c = self.config
        return {
            **scoring_metadata(self.contour, c),
            "w_neighbour": c.w_neighbour,
            "neighbour_width": c.neighbour_width,
            "neighbour_cutoff": c.neighbour_cutoff,
            "neighbour_prediction": "last position plus last displacement",
        }

    def obstacle_field(self, points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
        """M_p (eq. 12, or Passino's max) unweighted, at (..., D) points."""
        return obstacle_map(points, obstacles, self.config.obstacle_combine)
