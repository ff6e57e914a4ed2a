"""The world: workspace bounds and Gaussian obstacles, the map M_p of eq. (12).

M_p(x) = sum_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (eq. 12, `sum`)
M_p(x) = max_i c_i exp(-||x - x_s^i||^2 / v_i^2)            (Passino, `max`)

Points are (..., D): nothing here assumes D = 2 except the map's grid.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from troop.config.schema import ObstacleCombine
from troop.core.motion import ObstacleTrack
from troop.core.peaks import peaks_on_contour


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
    """M_p at (..., D) points -> (...): eq. (12) for `sum`, the largest peak for `max`."""
    flat = points.reshape(-1, points.shape[-1])
    n = len(obstacles)
    owner = np.repeat(np.arange(len(flat)), n)
    values = peaks_on_contour(
        flat,
        np.eye(1, flat.shape[1]),  # one direction at radius 0: the point itself
        0.0,
        owner,
        np.tile(obstacles.centres, (len(flat), 1)),
        np.tile(obstacles.widths, len(flat)),
        np.tile(obstacles.weights, len(flat)),
        combine,
    )
    return values.reshape(points.shape[:-1])


def map_grid(workspace: Workspace, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres of a cells x cells grid over a 2-D workspace -> ((rows, cols, 2), (2,) cell
    size). Row 0 is the lowest y; column 0 the lowest x."""
    size = (workspace.upper - workspace.lower) / cells
    xs = workspace.lower[0] + (np.arange(cells) + 0.5) * size[0]
    ys = workspace.lower[1] + (np.arange(cells) + 0.5) * size[1]
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx, gy], axis=-1), size


def core_distances(points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
    """(k, D) points -> (k, n) distance to each centre in units of its width v_i."""
    diff = points[:, None, :] - obstacles.centres[None, :, :]
    return np.linalg.norm(diff, axis=-1) / obstacles.widths
