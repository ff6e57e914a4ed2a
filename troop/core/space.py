"""The space a troop moves in: the plane (D = 2) or three dimensions (D = 3, aerial troops).

A heading is an angle in the plane, as the paper's theta, and a unit vector in 3-D, where
there is no angle to give: `headings` arrays are (m,) angles or (m, 3) unit vectors, and
`heading_vectors` turns either into (m, D) unit vectors. The sampled contour's directions are
theta_m = m 2 pi / N in the plane and N points of a Fibonacci lattice on the sphere in 3-D.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from troop.core.geometry import unit_vectors

GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))  # 2 pi / phi^2: the lattice's turn per point


def fibonacci_directions(n: int) -> np.ndarray:
    """(N, 3) unit vectors of the Fibonacci lattice: heights z_m = 1 - (2m + 1) / N (equal
    areas between them), longitudes phi_m = m times the golden angle, m = 0..N-1."""
    m = np.arange(n)
    z = 1.0 - (2.0 * m + 1.0) / n
    rho = np.sqrt(1.0 - z * z)
    phi = m * GOLDEN_ANGLE
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=-1)


def contour_angles(n_directions: int) -> np.ndarray:
    """(N,) theta_m = m 2 pi / N, m = 0..N-1 (Step 1)."""
    return np.arange(n_directions) * (2.0 * np.pi / n_directions)


def contour_headings(n_directions: int, dims: int) -> np.ndarray:
    """The N contour headings: (N,) angles theta_m in the plane, (N, 3) lattice directions."""
    return contour_angles(n_directions) if dims == 2 else fibonacci_directions(n_directions)


@cache
def contour_directions(n_directions: int, dims: int = 2) -> np.ndarray:
    """(N, D) unit vectors u_m of the contour headings, read-only, computed once per N and D."""
    directions = heading_vectors(contour_headings(n_directions, dims))
    directions.setflags(write=False)
    return directions


def heading_vectors(headings: np.ndarray) -> np.ndarray:
    """(m,) angles -> (m, 2) [cos, sin]; (m, 3) unit vectors as they are."""
    return unit_vectors(headings) if headings.ndim == 1 else headings


def toward(offsets: np.ndarray) -> np.ndarray:
    """The headings of (m, D) offsets: (m,) angles in the plane, (m, 3) unit vectors in 3-D
    (+x for a zero offset, as arctan2(0, 0) = 0 gives in the plane)."""
    if offsets.shape[1] == 2:
        return np.arctan2(offsets[:, 1], offsets[:, 0])
    norms = np.linalg.norm(offsets, axis=1, keepdims=True)
    units = np.divide(offsets, norms, out=np.zeros_like(offsets), where=norms > 0)
    units[norms[:, 0] == 0, 0] = 1.0
    return units


def kept_headings(moving: np.ndarray, new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """Per vehicle the new heading where (m,) `moving`, else the old one (either shape)."""
    return np.where(moving.reshape(-1, *(1,) * (new.ndim - 1)), new, old)


def sphere_points(u: np.ndarray) -> np.ndarray:
    """(2, n) draws U ~ U[0, 1) -> (n, 3) directions uniform on the sphere (Archimedes: the
    height z = 2 U_0 - 1 is uniform, the longitude 2 pi U_1)."""
    z = 2.0 * u[0] - 1.0
    rho = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = 2.0 * np.pi * u[1]
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=-1)


def random_directions(rng: np.random.Generator, n: int, dims: int) -> np.ndarray:
    """(n, D) uniform random unit vectors: headings ~ U[0, 2 pi) in the plane (one draw each),
    `sphere_points` of two draws each in 3-D."""
    if dims == 2:
        return unit_vectors(rng.uniform(0.0, 2.0 * np.pi, size=n))
    return sphere_points(rng.random((2, n)))
