"""The world: workspace bounds and Gaussian obstacles, the map M_p of eq. (12).

M_p(x) = sum_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (eq. 12, `sum`)
M_p(x) = max_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (Passino, `max`)

Points are (..., D): nothing here assumes D = 2 except the map's grid.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from troop.config.schema import ObstacleCombine
from troop.core.geometry import squared_gaps
from troop.core.motion import ObstacleTrack
from troop.core.peaks import EXPONENT_FLOOR


@dataclass(frozen=True)
class Workspace:
    lower: np.ndarray  # (D,) lowest corner, e.g. [xmin, ymin]
    upper: np.ndarray  # (D,) highest corner

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(..., D) -> (...) bool: inside or on the bounds."""
        return np.all((points >= self.lower) & (points <= self.upper), axis=-1)

    def clamp(self, points: np.ndarray) -> np.ndarray:
        """Clip (..., D) points into the workspace."""
        return np.clip(points, self.lower, self.upper)


@dataclass(frozen=True)
class Obstacles:
    centres: np.ndarray  # (n, D) x_s^i
    weights: np.ndarray  # (n,) c_i > 0
    widths: np.ndarray  # (n,) v_i > 0

    def __len__(self) -> int:
        return len(self.weights)


@dataclass(frozen=True)
class World:
    """The workspace and its obstacles: static, or moving along a track (`troop.core.motion`).
    The loop asks for the obstacles of every step; what each vehicle knows of them is the
    sensing's (`troop.core.sensing`)."""

    workspace: Workspace
    obstacles: Obstacles  # at step 0
    track: ObstacleTrack | None = None  # moving obstacles' centres per step; None: static

    @property
    def moving(self) -> bool:
        return self.track is not None

    def obstacles_at(self, step: int) -> Obstacles:
        """The obstacles (their true centres) at step k."""
        if self.track is None:
            return self.obstacles
        return replace(self.obstacles, centres=self.track.at(step))


def obstacle_map(points: np.ndarray, obstacles: Obstacles, combine: ObstacleCombine) -> np.ndarray:
    """M_p at (..., D) points -> (...): eq. (12) c exp(-||x - x_s||^2 / v^2) summed over the
    obstacles (`sum`), or the largest peak (`max`).

    Bit for bit the values `peaks_on_contour` gives at radius 0 (a contour of one direction:
    the point itself), whose exponent is then its offset ln c - ||d||^2 / v^2 exactly: exp of
    those, floored as it floors them, added obstacle by obstacle in order as its sparse sum adds
    them (or their largest taken).
    """
    flat = points.reshape(-1, points.shape[-1])
    if len(obstacles) == 0:
        return np.zeros(points.shape[:-1])
    z = squared_gaps(flat, obstacles.centres)  # (P, n), in place from here on (fewer pages)
    z *= 1.0 / obstacles.widths**2
    np.subtract(np.log(obstacles.weights), z, out=z)  # ln c - ||d||^2 / v^2
    if np.any(z < EXPONENT_FLOOR):
        np.maximum(z, EXPONENT_FLOOR, out=z)
    if combine is ObstacleCombine.max:
        values = np.exp(z.max(axis=1))
    else:
        peaks = np.exp(z, out=z)
        values = peaks[:, 0].copy()
        for j in range(1, peaks.shape[1]):  # in order, as the sparse sum of peaks_on_contour
            values += peaks[:, j]
    return values.reshape(points.shape[:-1])


def map_height(workspace: Workspace) -> float | None:
    """The height of the map's horizontal slice in 3-D: the middle of the workspace's z range
    (None in the plane, where the map is the whole workspace)."""
    if len(workspace.lower) == 2:
        return None
    return float(0.5 * (workspace.lower[2] + workspace.upper[2]))


def map_grid(workspace: Workspace, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres of a cells x cells grid over the workspace's x and y -> ((rows, cols, D),
    (2,) cell size); in 3-D at z = `map_height`. Row 0 is the lowest y; column 0 the lowest x."""
    size = (workspace.upper[:2] - workspace.lower[:2]) / cells
    xs = workspace.lower[0] + (np.arange(cells) + 0.5) * size[0]
    ys = workspace.lower[1] + (np.arange(cells) + 0.5) * size[1]
    gx, gy = np.meshgrid(xs, ys)
    height = map_height(workspace)
    if height is None:
        return np.stack([gx, gy], axis=-1), size
    return np.stack([gx, gy, np.full_like(gx, height)], axis=-1), size


def core_distances(points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
    """(k, D) points -> (k, n) distance to each centre in units of its width v_i."""
    diff = points[:, None, :] - obstacles.centres[None, :, :]
    return np.linalg.norm(diff, axis=-1) / obstacles.widths
