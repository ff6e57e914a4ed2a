"""The sampled-contour planner (Section 4.1, Steps 1-5).

Each vehicle i scores N points x_im = p_i + r [cos theta_m, sin theta_m], theta_m = m 2 pi / N, with
  J_im = w1 M_p(x_im) + w2 g(x_im) + w3 sum_j exp(-||x_im - q_j||^2 / s^2)
(obstacles, goal, neighbours at their predicted positions q_j) and steps toward argmin_m J_im.
Arrays: positions (m, 2), costs (m, N).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from troop.config import GoalCost, PlannerConfig
from troop.world import Obstacles, obstacle_map


@dataclass(frozen=True)
class CostTerms:
    """The weighted terms of every vehicle's contour points, each (m, N)."""

    goal: np.ndarray  # w2 * g
    obstacle: np.ndarray  # w1 * M_p
    neighbour: np.ndarray  # w3 * neighbour peaks
    composite: np.ndarray  # their sum

    @property
    def chosen(self) -> np.ndarray:
        """(m,) index of the cheapest contour point, ties to the lowest index (Step 5)."""
        return np.argmin(self.composite, axis=1)


def contour_angles(n_directions: int) -> np.ndarray:
    """(N,) theta_m = m 2 pi / N, m = 0..N-1 (Step 1)."""
    return np.arange(n_directions) * (2.0 * np.pi / n_directions)


def unit_vectors(angles: np.ndarray) -> np.ndarray:
    """(...,) angles -> (..., 2) unit vectors."""
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def sample_contour(positions: np.ndarray, directions: np.ndarray, radius: float) -> np.ndarray:
    """(m, 2) positions, (N, 2) unit directions -> (m, N, 2) contour points."""
    return positions[:, None, :] + radius * directions[None, :, :]


def goal_cost(points: np.ndarray, targets: np.ndarray, kind: GoalCost) -> np.ndarray:
    """(m, N, 2) points, (m, 2) targets -> (m, N) distance (paper) or squared distance (Passino)."""
    diff = points - targets[:, None, :]
    squared = np.einsum("mnk,mnk->mn", diff, diff)
    return squared if kind is GoalCost.squared else np.sqrt(squared)


def neighbour_pairs(positions: np.ndarray, predicted: np.ndarray, reach: float) -> np.ndarray:
    """(K, 2) pairs (i, j), i != j, with ||p_i - q_j|| < reach, sorted by i then j (KD-tree)."""
    pairs = cKDTree(positions).sparse_distance_matrix(
        cKDTree(predicted), reach, output_type="ndarray"
    )
    ij = np.stack([pairs["i"], pairs["j"]], axis=1).astype(np.intp)
    ij = ij[ij[:, 0] != ij[:, 1]]
    return ij[np.lexsort((ij[:, 1], ij[:, 0]))]


def neighbour_cost(
    positions: np.ndarray,
    predicted: np.ndarray,
    directions: np.ndarray,
    radius: float,
    width: float,
    cutoff: float,
) -> np.ndarray:
    """(m, N) sum over other vehicles j of exp(-||x_im - q_j||^2 / width^2).

    Peaks whose centre is farther than radius + cutoff * width from p_i are left out; each one
    left out is below exp(-cutoff^2) at every contour point.
    """
    m, n = len(positions), len(directions)
    cost = np.zeros((m, n))
    pairs = neighbour_pairs(positions, predicted, radius + cutoff * width)
    if len(pairs) == 0:
        return cost
    d = positions[pairs[:, 0]] - predicted[pairs[:, 1]]  # (K, 2)
    # ||d + r u_m||^2 = ||d||^2 + r^2 + 2 r d.u_m
    z = d @ (directions.T * (-2.0 * radius / width**2))
    z -= ((np.einsum("kj,kj->k", d, d) + radius**2) / width**2)[:, None]
    rows, starts = np.unique(pairs[:, 0], return_index=True)
    cost[rows] = np.add.reduceat(np.exp(z, out=z), starts, axis=0)
    return cost


def contour_costs(
    positions: np.ndarray,
    predicted: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    planner: PlannerConfig,
) -> CostTerms:
    """Score every vehicle's contour (Steps 3-4): the weighted terms and their sum."""
    directions = unit_vectors(contour_angles(planner.n_directions))
    points = sample_contour(positions, directions, planner.contour_radius)
    goal = planner.w_goal * goal_cost(points, targets, planner.goal_cost)
    obstacle = planner.w_obstacle * obstacle_map(points, obstacles, planner.obstacle_combine)
    if planner.w_neighbour == 0.0:
        neighbour = np.zeros_like(goal)
    else:
        neighbour = planner.w_neighbour * neighbour_cost(
            positions,
            predicted,
            directions,
            planner.contour_radius,
            planner.neighbour_width,
            planner.neighbour_cutoff,
        )
    return CostTerms(goal, obstacle, neighbour, goal + obstacle + neighbour)
