"""Pair searches over the vehicles of one pose: the neighbour term, the safe-distance shift and
the smallest separation all ask one `Proximity` (one KD-tree over the positions).

With world labels (batched worlds: vehicle v belongs to world[v]), vehicles of different worlds
are never paired: the tree holds one more coordinate, world * APART, whose zero difference
within a world leaves every squared distance bit-identical to a tree without it, and which puts
any two worlds at least APART apart. Arrays: positions (m, D), world (m,) int, pairs (K, 2).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

APART = 1e12  # the world coordinate's unit: beyond any radius or workspace (exact up to 3e7 worlds)


class Proximity:
    """Pairs of nearby vehicles at one pose, never across worlds (world=None: one world)."""

    def __init__(self, positions: np.ndarray, world: np.ndarray | None = None) -> None:
        self.positions = positions
        self.world = world
        points = positions if world is None else np.column_stack([positions, world * APART])
        self.tree = cKDTree(points, balanced_tree=False)

    @property
    def n_worlds(self) -> int:
        """W: 1 without world labels, else the largest label plus one."""
        return 1 if self.world is None else int(self.world.max(initial=-1)) + 1

    def pairs(self, radius: float) -> np.ndarray:
        """(K, 2) pairs (i, j), i < j, of one world with ||p_i - p_j|| <= radius, sorted by i
        then j."""
        pairs = self.tree.query_pairs(radius, output_type="ndarray").astype(np.intp)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]

    def smallest(self) -> np.ndarray:
        """(W,) the smallest distance between two vehicles of each world (inf: fewer than two)."""
        if len(self.positions) < 2:
            return np.full(self.n_worlds, np.inf)
        distances, _ = self.tree.query(self.tree.data, k=2)
        nearest = np.asarray(distances)[:, 1]  # asarray: no copy, types the array
        if self.world is None:
            return nearest.min(keepdims=True)
        smallest = np.full(self.n_worlds, np.inf)
        np.minimum.at(smallest, self.world, np.where(nearest < APART, nearest, np.inf))
        return smallest
