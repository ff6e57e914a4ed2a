"""Moving obstacles (`scenario.obstacles.motion`): each obstacle's centre at step k.

- constant_velocity: obstacle i keeps a speed s_i ~ U[speed_range] (distance per step) and a
  heading phi_i ~ U[0, 2 pi) (in 3-D a direction uniform on the sphere), both drawn once.
- random_walk: at every step each obstacle moves s ~ U[speed_range] in a new heading ~ U[0, 2 pi)
  (in 3-D a new uniform direction).

A centre that would leave the workspace is reflected at its bounds (a mirror: that component of
the velocity flips), so obstacles stay inside for any speed. Draws come from the
`obstacle_motion` stream alone. Arrays: centres (n, D), velocities (n, D).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from troop.config.schema import ObstacleMotion
from troop.core.space import random_directions


def reflect(
    centres: np.ndarray, velocities: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Fold (n, D) points into [lower, upper] as mirrors would; flip the velocity component of
    every odd number of reflections. -> (centres, velocities)."""
    side = upper - lower
    folds = np.floor((centres - lower) / side)
    inside = (centres - lower) - folds * side  # in [0, side)
    odd = folds % 2 == 1
    return lower + np.where(odd, side - inside, inside), np.where(odd, -velocities, velocities)


def random_velocities(
    rng: np.random.Generator, n: int, speed_range: list[float], dims: int = 2
) -> np.ndarray:
    """(n, D) velocities: speeds ~ U[lo, hi], then uniform directions (`random_directions`)."""
    speeds = rng.uniform(speed_range[0], speed_range[1], size=n)
    return speeds[:, None] * random_directions(rng, n, dims)


@dataclass
class ObstacleTrack:
    """The centres of moving obstacles at steps 0, 1, 2, ...: computed in order on demand and
    kept (k steps of n obstacles hold k n D floats), so any step can be asked again."""

    kind: ObstacleMotion  # constant_velocity or random_walk
    lower: np.ndarray  # (D,) the workspace's bounds
    upper: np.ndarray
    speed_range: list[float]
    rng: np.random.Generator
    centres: list[np.ndarray]  # [(n, D)] one per step computed so far (step 0 given)
    velocity: np.ndarray = field(init=False)  # (n, D) constant_velocity's, after the last step

    def __post_init__(self) -> None:
        n, dims = self.centres[0].shape
        self.velocity = np.zeros((n, dims))  # random_walk draws its own at every step
        if self.kind is ObstacleMotion.constant_velocity:
            self.velocity = random_velocities(self.rng, n, self.speed_range, dims)

    def at(self, k: int) -> np.ndarray:
        """(n, D) centres at step k."""
        while len(self.centres) <= k:
            self.advance()
        return self.centres[k]

    def advance(self) -> None:
        if self.kind is ObstacleMotion.random_walk:
            n, dims = self.velocity.shape
            self.velocity = random_velocities(self.rng, n, self.speed_range, dims)
        centres, self.velocity = reflect(
            self.centres[-1] + self.velocity, self.velocity, self.lower, self.upper
        )
        self.centres.append(centres)
