"""Sums (or maxima) of Gaussian peaks c exp(-||x - x_s||^2 / v^2) on sampled contours: the kernel
of the obstacle map M_p (eq. 12) and of the neighbour term.

Shapes: centres (m, D), directions (N, D), in any dimension D.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import csr_matrix

from troop.config.schema import ObstacleCombine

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

    centres (m, D) p_i, directions (N, D) u_m. Each of the K peaks belongs to one vehicle:
    owner (K,) sorted ascending, peaks (K, D) x_s, widths (K,) v, weights (K,) c > 0. A vehicle's
    peaks are summed (eq. 12) or the largest is taken (Passino); a vehicle with none scores 0.
    The exponent is affine in u: ln c - (||d||^2 + r^2)/v^2 - (2 r / v^2) d.u with d = p - x_s.
    Rows are processed in cache-sized blocks that never split a vehicle's peaks. With
    dtype=float32 the per-point work runs in single precision (exponents come from float64
    slopes and offsets; each peak's relative error stays below (|z| + 1) * 2^-23).
    """
    cost = np.zeros((len(centres), len(directions)))
    if len(owner) == 0:
        return cost
    dims = centres.shape[1]
    d = centres[owner] - peaks
    inv_v2 = 1.0 / widths**2
    affine = np.empty((len(owner), dims + 1))  # z = [slopes..., offset] @ [u; 1]
    affine[:, :dims] = d * (-2.0 * radius * inv_v2)[:, None]
    affine[:, dims] = np.log(weights) - (np.einsum("kj,kj->k", d, d) + radius**2) * inv_v2
    lowest = affine[:, dims] - np.hypot.reduce(affine[:, :dims], axis=1)
    floor = bool(np.any(lowest < EXPONENT_FLOOR))
    basis: np.ndarray = np.vstack([directions.T, np.ones(len(directions))]).astype(dtype)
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
