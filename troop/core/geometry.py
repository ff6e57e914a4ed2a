"""Small geometry shared by the planners, the loop and the recorders."""

from __future__ import annotations

import itertools

import numpy as np

ONE_THREAD = 1 << 18  # OpenBLAS runs a gemm on one thread below M N K = 2^18 (its default)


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


def squared_gaps(points: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """(P, D) points, (n, D) centres -> (P, n) ||p - c||^2, the D columns' squares added in
    order as `squared_norms` adds them (the same bits), a column of gaps at a time and in place:
    a (P, n, D) broadcast whose last axis is 2 or 3 long costs numpy several times more."""
    total = np.subtract(points[:, :1], centres[:, 0])
    np.square(total, out=total)
    gap = np.empty_like(total)
    for column in range(1, points.shape[1]):
        np.subtract(points[:, column, None], centres[:, column], out=gap)
        total += np.square(gap, out=gap)
    return total


def matmul_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """(M, K) @ (K, N) -> (M, N), in calls of at most ONE_THREAD / (K N) rows, each of at least
    two rows unless M is one. OpenBLAS gives a row the same bits in any gemm of two rows or more
    (a single row takes its gemv path), so the pieces change no bit; on one thread each, they
    never wait for a second thread, which at these sizes costs more than it saves."""
    out = np.empty((len(a), b.shape[1]), np.result_type(a, b)) if out is None else out
    pieces = -(-len(a) * a.shape[1] * b.shape[1] // (ONE_THREAD - 1))  # ceil
    pieces = max(1, min(pieces, len(a) // 2))
    bounds = np.arange(pieces + 1) * len(a) // pieces
    for lo, hi in itertools.pairwise(bounds.tolist()):
        np.matmul(a[lo:hi], b, out=out[lo:hi])
    return out
