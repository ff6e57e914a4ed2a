"""Sums (or maxima) of Gaussian peaks c exp(-||x - x_s||^2 / v^2) on sampled contours: the kernel
of the obstacle map M_p (eq. 12) and of the neighbour term.

Shapes: centres (m, D), directions (N, D), in any dimension D.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
from scipy.sparse._sparsetools import csr_matvecs  # csr @ dense's kernel, with no matrix to build

from troop.config.schema import ObstacleCombine
from troop.core.geometry import matmul_rows, squared_norms


class Scratch:
    """One reusable buffer for the largest temporary of a step (the peaks' exponentials, K x N):
    a fresh array of megabytes costs a page fault per 4 KiB on first touch, more than the
    arithmetic over it. The core is single-threaded; an array taken is valid until the next."""

    def __init__(self) -> None:
        self.buffer = np.empty(0, dtype=np.uint8)

    def take(self, rows: int, columns: int, dtype: type | np.dtype) -> np.ndarray:
        """An uninitialised (rows, columns) array of `dtype` over the buffer (grown if short)."""
        size = rows * columns * np.dtype(dtype).itemsize
        if len(self.buffer) < size:
            self.buffer = np.empty(size + size // 4, dtype=np.uint8)  # room to grow a little
        return self.buffer[:size].view(dtype).reshape(rows, columns)


SCRATCH = Scratch()
EXPONENT_FLOOR = -700.0  # exp(-700) ~ 1e-304: keeps exp out of float64's slow underflow path
BLOCK_VALUES = 1 << 17  # (rows x N) values per block (1 MiB of float64): it stays in L2
CHUNK_VALUES = 1 << 20  # values per sparse sum (8 blocks): the buffer stays in cache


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
    cuts: np.ndarray | None = None,
) -> np.ndarray:
    """Gaussian peaks c exp(-||x - x_s||^2 / v^2) at contour points x = p_i + r u_m -> (m, N).

    centres (m, D) p_i, directions (N, D) u_m. Each of the K peaks belongs to one vehicle:
    owner (K,) sorted ascending, peaks (K, D) x_s, widths (K,) v, weights (K,) c > 0. A vehicle's
    peaks are summed (eq. 12) or the largest is taken (Passino); a vehicle with none scores 0.
    The exponent is affine in u: ln c - (||d||^2 + r^2)/v^2 - (2 r / v^2) d.u with d = p - x_s.
    Exponents and exponentials are computed in blocks of peak rows between the (B + 1,) `cuts`
    (None: cache-sized, `block_cuts`), which never split a vehicle's peaks, each one matmul and
    one exponential (floored at EXPONENT_FLOOR in a block where a peak needs it); the sum is a
    sparse pass per chunk of blocks adding each vehicle's peaks in order. With dtype=float32
    the per-point work runs in single precision: the exponent's coefficients (z = a . [u; 1],
    from float64) are rounded to float32, and each peak's relative error stays below
    (sum |a| + 1) 2^-22.
    """
    if len(owner) == 0:
        return np.zeros((len(centres), len(directions)), dtype)
    cuts = block_cuts(owner, len(directions)) if cuts is None else cuts
    affine, lowest = exponents(centres, radius, owner, peaks, widths, weights)
    floored = np.logical_or.reduceat(lowest < EXPONENT_FLOOR, cuts[:-1])  # (B,) per block
    basis = contour_basis(directions, dtype)
    affine = affine.astype(dtype, copy=False)
    if combine is ObstacleCombine.max:
        return largest_peaks(affine, basis, floored, owner, cuts, len(centres))
    return summed_peaks(affine, basis, floored, owner, cuts, len(centres))


def owner_starts(owner: np.ndarray) -> np.ndarray:
    """The first peak row of each owner in the sorted (K,) `owner`."""
    return np.flatnonzero(np.diff(owner, prepend=-1))


def block_cuts(owner: np.ndarray, n: int) -> np.ndarray:
    """(B + 1,) edges of blocks of about BLOCK_VALUES // n peak rows that never split an
    owner's peaks: the first owner start at or after each multiple of the block."""
    starts = owner_starts(owner)
    block = max(1, BLOCK_VALUES // n)
    bounds = np.append(starts, len(owner))
    return np.unique(bounds[np.searchsorted(starts, np.arange(0, len(owner) + block, block))])


def exponents(
    centres: np.ndarray,
    radius: float,
    owner: np.ndarray,
    peaks: np.ndarray,
    widths: np.ndarray,
    weights: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Each peak's exponent, affine in the direction u -> (K, D+1) float64 [slopes..., offset]
    and (K,) its lowest value over unit directions (peaks_on_contour's arguments)."""
    dims = centres.shape[1]
    d = np.take(centres, owner, axis=0) - peaks  # take: a gather of rows, faster than [owner]
    squared = squared_norms(d)
    inv_v2 = 1.0 / widths**2
    slope = -2.0 * radius * inv_v2
    affine = np.empty((len(owner), dims + 1))  # z = [slopes..., offset] @ [u; 1]
    for column in range(dims):  # column by column: faster than one broadcast into a view
        np.multiply(d[:, column], slope, out=affine[:, column])
    affine[:, dims] = np.log(weights) - (squared + radius**2) * inv_v2
    return affine, affine[:, dims] - 2.0 * radius * np.sqrt(squared) * inv_v2  # offset - |slope|


def contour_basis(directions: np.ndarray, dtype: type | np.dtype) -> np.ndarray:
    """(D+1, N) [u; 1] of the (N, D) directions in `dtype`: an exponent is affine @ basis.
    Read-only, built once per directions and dtype (a step asks for it three times)."""
    return basis_of(directions.tobytes(), directions.shape, directions.dtype.str, np.dtype(dtype))


@functools.lru_cache(maxsize=64)
def basis_of(raw: bytes, shape: tuple[int, ...], kind: str, dtype: np.dtype) -> np.ndarray:
    directions = np.frombuffer(raw, dtype=kind).reshape(shape)
    basis = np.vstack([directions.T, np.ones(len(directions))]).astype(dtype, copy=False)
    basis.setflags(write=False)
    return basis


def summed_peaks(
    affine: np.ndarray,
    basis: np.ndarray,
    floored: np.ndarray,
    owner: np.ndarray,
    cuts: np.ndarray,
    m: int,
) -> np.ndarray:
    """(m, N) the sum of each vehicle's peaks (eq. 12): exponentials block by block (`cuts`)
    into a reused buffer of up to CHUNK_VALUES, each chunk of blocks summed in one sparse pass
    (scipy's csr @ dense kernel, straight into the cost rows) that adds each vehicle's peaks in
    order, while the chunk is still in cache."""
    n = basis.shape[1]
    cost = np.zeros((m, n), basis.dtype)
    flat = cost.reshape(-1)  # a view: the sparse kernel adds into it
    first = np.searchsorted(owner, np.arange(m + 1))  # vehicle i's peaks: first[i] to first[i + 1]
    per_chunk = max(1, CHUNK_VALUES // BLOCK_VALUES)
    for start in range(0, len(cuts) - 1, per_chunk):
        blocks = cuts[start : start + per_chunk + 1].tolist()
        lo, hi = blocks[0], blocks[-1]
        chunk = SCRATCH.take(hi - lo, n, basis.dtype)
        for b, (a, c) in enumerate(itertools.pairwise(blocks), start):
            z = matmul_rows(affine[a:c], basis, out=chunk[a - lo : c - lo])
            if floored[b]:
                np.maximum(z, EXPONENT_FLOOR, out=z)
            np.exp(z, out=z)
        low, high = int(owner[lo]), int(owner[hi - 1]) + 1  # the chunk's vehicles
        csr_matvecs(  # cost[low:high] += members @ chunk, row i adding its peaks in order
            high - low,
            hi - lo,
            n,
            first[low : high + 1] - lo,
            np.arange(hi - lo),
            np.ones(hi - lo, basis.dtype),
            chunk.reshape(-1),
            flat[low * n : high * n],
        )
    return cost


def largest_peaks(
    affine: np.ndarray,
    basis: np.ndarray,
    floored: np.ndarray,
    owner: np.ndarray,
    cuts: np.ndarray,
    m: int,
) -> np.ndarray:
    """(m, N) each vehicle's largest peak (Passino), block by block (`cuts`)."""
    cost = np.zeros((m, basis.shape[1]), basis.dtype)
    starts = owner_starts(owner)
    rows = owner[starts]
    groups = np.searchsorted(starts, cuts)  # the owners of block b: groups[b] to groups[b + 1]
    buffer = np.empty((np.diff(cuts).max(), basis.shape[1]), dtype=basis.dtype)
    for b, ((lo, hi), (first, last)) in enumerate(
        zip(itertools.pairwise(cuts), itertools.pairwise(groups), strict=True)
    ):
        z = matmul_rows(affine[lo:hi], basis, out=buffer[: hi - lo])
        if floored[b]:
            np.maximum(z, EXPONENT_FLOOR, out=z)
        cost[rows[first:last]] = np.exp(np.maximum.reduceat(z, starts[first:last] - lo, axis=0))
    return cost
