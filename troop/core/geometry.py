"""Small geometry shared by the planners, the loop and the recorders."""

from __future__ import annotations

import numpy as np


def unit_vectors(angles: np.ndarray) -> np.ndarray:
    """(...,) angles in the plane -> (..., 2) unit vectors [cos, sin]."""
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def sample_contour(positions: np.ndarray, directions: np.ndarray, radius: float) -> np.ndarray:
    """(m, D) positions, (N, D) unit directions -> (m, N, D) points at `radius` around each."""
    return positions[:, None, :] + radius * directions[None, :, :]


def squared_norms(d: np.ndarray) -> np.ndarray:
    """(K, D) -> (K,) sum of squares over the D columns in order, as a KD-tree sums them (and
    as einsum("kj,kj->k") does, bit for bit), column by column: faster for a few columns."""
    total = d[:, 0] * d[:, 0]
    for column in range(1, d.shape[1]):
        total += d[:, column] * d[:, column]
    return total
