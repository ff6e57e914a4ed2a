"""The world: workspace bounds and Gaussian obstacles, the map M_p of eq. (12).

M_p(x) = sum_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (eq. 12, `sum`)
M_p(x) = max_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (Passino, `max`)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from troop.config import ObstacleCombine


@dataclass(frozen=True)
class Workspace:
    lower: np.ndarray  # (2,) [xmin, ymin]
    upper: np.ndarray  # (2,) [xmax, ymax]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) -> (...) bool: inside or on the bounds."""
        return np.all((points >= self.lower) & (points <= self.upper), axis=-1)

    def clamp(self, points: np.ndarray) -> np.ndarray:
        """Clip (..., 2) points into the workspace."""
        return np.clip(points, self.lower, self.upper)


@dataclass(frozen=True)
class Obstacles:
    centres: np.ndarray  # (n, 2) x_s^i
    weights: np.ndarray  # (n,) c_i > 0
    widths: np.ndarray  # (n,) v_i > 0

    def __len__(self) -> int:
        return len(self.weights)

    def exponent_matrix(self) -> np.ndarray:
        """(4, n) W with [x, y, x^2+y^2, 1] @ W = ln c_i - ||x - x_s^i||^2 / v_i^2.

        Expanding the square turns every peak's exponent into one matrix product.
        """
        inv_v2 = 1.0 / self.widths**2
        w = np.empty((4, len(self)))
        w[0:2] = 2.0 * self.centres.T * inv_v2
        w[2] = -inv_v2
        w[3] = np.log(self.weights) - np.sum(self.centres**2, axis=1) * inv_v2
        return w


def gaussian_exponents(points: np.ndarray, exponent_matrix: np.ndarray) -> np.ndarray:
    """(k, 2) points and a (4, n) exponent matrix -> (k, n) peak exponents."""
    augmented = np.empty((len(points), 4))
    augmented[:, 0:2] = points
    augmented[:, 2] = np.einsum("ij,ij->i", points, points)
    augmented[:, 3] = 1.0
    return augmented @ exponent_matrix


def obstacle_map(points: np.ndarray, obstacles: Obstacles, combine: ObstacleCombine) -> np.ndarray:
    """M_p at (..., 2) points -> (...): eq. (12) for `sum`, the largest peak for `max`."""
    flat = points.reshape(-1, 2)
    if len(obstacles) == 0:
        return np.zeros(points.shape[:-1])
    z = gaussian_exponents(flat, obstacles.exponent_matrix())
    if combine is ObstacleCombine.max:
        values = np.exp(z.max(axis=1))
    else:
        values = np.exp(z, out=z) @ np.ones(len(obstacles))
    return values.reshape(points.shape[:-1])


def map_grid(workspace: Workspace, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres of a cells x cells grid over the workspace -> ((rows, cols, 2), (2,) cell size).

    Row 0 is the lowest y; column 0 the lowest x.
    """
    size = (workspace.upper - workspace.lower) / cells
    xs = workspace.lower[0] + (np.arange(cells) + 0.5) * size[0]
    ys = workspace.lower[1] + (np.arange(cells) + 0.5) * size[1]
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx, gy], axis=-1), size


def core_distances(points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
    """(k, 2) points -> (k, n) distance to each centre in units of its width v_i."""
    diff = points[:, None, :] - obstacles.centres[None, :, :]
    return np.linalg.norm(diff, axis=-1) / obstacles.widths
