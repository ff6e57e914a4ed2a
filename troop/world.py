"""The world: workspace bounds and Gaussian obstacles, the map M_p of eq. (12).

M_p(x) = sum_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (eq. 12, `sum`)
M_p(x) = max_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (Passino, `max`)
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix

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


EXPONENT_FLOOR = -700.0  # exp(-700) ~ 1e-304: keeps exp out of float64's slow underflow path
BLOCK_VALUES = 1 << 17  # (rows x N) values per block (1 MiB of float64): it stays in L2


def peaks_on_contour(
    centres: np.ndarray,
    directions: np.ndarray,
    radius: float,
    owner: np.ndarray,
    peaks: np.ndarray,
    widths: np.ndarray,
    weights: np.ndarray,
    combine: ObstacleCombine,
    dtype: type = np.float64,
) -> np.ndarray:
    """Gaussian peaks c exp(-||x - x_s||^2 / v^2) at contour points x = p_i + r u_m -> (m, N).

    centres (m, 2) p_i, directions (N, 2) u_m. Each of the K peaks belongs to one vehicle:
    owner (K,) sorted ascending, peaks (K, 2) x_s, widths (K,) v, weights (K,) c > 0. A vehicle's
    peaks are summed (eq. 12) or the largest is taken (Passino); a vehicle with none scores 0.
    The exponent is affine in u: ln c - (||d||^2 + r^2)/v^2 - (2 r / v^2) d.u with d = p - x_s.
    Rows are processed in cache-sized blocks that never split a vehicle's peaks. With
    dtype=float32 the per-point work runs in single precision (exponents come from float64
    slopes and offsets; each peak's relative error stays below (|z| + 1) * 2^-23).
    """
    cost = np.zeros((len(centres), len(directions)))
    if len(owner) == 0:
        return cost
    d = centres[owner] - peaks
    inv_v2 = 1.0 / widths**2
    affine = np.empty((len(owner), 3))  # z = [slope_x, slope_y, offset] @ [u_x; u_y; 1]
    affine[:, 0:2] = d * (-2.0 * radius * inv_v2)[:, None]
    affine[:, 2] = np.log(weights) - (np.einsum("kj,kj->k", d, d) + radius**2) * inv_v2
    floor = bool(np.any(affine[:, 2] - np.hypot(affine[:, 0], affine[:, 1]) < EXPONENT_FLOOR))
    basis = np.vstack([directions.T, np.ones(len(directions))]).astype(dtype)
    affine = affine.astype(dtype)
    starts = np.flatnonzero(np.diff(owner, prepend=-1))  # first peak of each owner
    rows = owner[starts]
    block = max(1, BLOCK_VALUES // len(directions))
    bounds = np.append(starts, len(owner))  # block edges: the first group start at or after each
    cuts = np.unique(bounds[np.searchsorted(starts, np.arange(0, len(owner) + block, block))])
    buffer = np.empty((np.diff(cuts).max(), len(directions)), dtype=dtype)
    for lo, hi in itertools.pairwise(cuts):
        z = np.matmul(affine[lo:hi], basis, out=buffer[: hi - lo])
        if floor:
            np.maximum(z, EXPONENT_FLOOR, out=z)
        first, last = np.searchsorted(starts, [lo, hi])
        local = starts[first:last] - lo
        if combine is ObstacleCombine.max:
            cost[rows[first:last]] = np.exp(np.maximum.reduceat(z, local, axis=0))
        else:
            np.exp(z, out=z)
            members = csr_matrix(
                (np.ones(hi - lo, dtype), np.arange(hi - lo), np.append(local, hi - lo)),
                shape=(len(local), hi - lo),
            )
            cost[rows[first:last]] = members @ z
    return cost


def obstacle_map(points: np.ndarray, obstacles: Obstacles, combine: ObstacleCombine) -> np.ndarray:
    """M_p at (..., 2) points -> (...): eq. (12) for `sum`, the largest peak for `max`."""
    flat = points.reshape(-1, 2)
    n = len(obstacles)
    owner = np.repeat(np.arange(len(flat)), n)
    values = peaks_on_contour(
        flat,
        np.array([[1.0, 0.0]]),
        0.0,
        owner,
        np.tile(obstacles.centres, (len(flat), 1)),
        np.tile(obstacles.widths, len(flat)),
        np.tile(obstacles.weights, len(flat)),
        combine,
    )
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
