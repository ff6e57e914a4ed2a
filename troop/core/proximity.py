"""Pair searches over the vehicles of one pose: the neighbour term, the safe-distance shift and
the smallest separation all ask one `Proximity`, which searches one KD-tree once.

The widest search of a pose is kept: a narrower one filters its pairs, the smallest separation
is the nearest of them, and the same vehicles after a step or a few (`moved`) filter them too
while no vehicle has moved far enough to bring in a pair the search left out (a tree search
reaches SKIN farther than asked, to last a few steps). Every filter is the exact
test d^2 <= radius^2 with d^2 summed as the tree sums it, so the pairs and distances are those
a tree of their own gives.

With world labels (batched worlds: vehicle v belongs to world[v]), vehicles of different worlds
are never paired: the tree holds one more coordinate, world * APART, whose zero difference
within a world leaves every squared distance bit-identical to a tree without it, and which puts
any two worlds at least APART apart. Arrays: positions (m, D), world (m,) int, pairs (K, 2).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from troop.core.geometry import squared_norms

SKIN = 0.5  # a tree search reaches this fraction farther, so that later poses can filter it
APART = 1e12  # the world coordinate's unit: beyond any radius or workspace (exact up to 3e7 worlds)
MARGIN = 1e-6  # widens the reach of a moved pose's search against rounding
DENSE = 16  # worlds of at most this many vehicles find their nearest pair over all pairs


class Proximity:
    """Pairs of nearby vehicles at one pose, never across worlds (world=None: one world)."""

    def __init__(
        self,
        positions: np.ndarray,
        world: np.ndarray | None = None,
        origin: Proximity | None = None,
    ) -> None:
        self.positions = positions
        self.world = world
        self.origin = origin  # a pose these vehicles moved from, whose search may cover this one
        self.radius = -np.inf  # the widest search so far, whose pairs `found` holds
        self.found = np.empty((0, 2), dtype=np.intp)  # (K, 2) i < j, sorted by i then j
        self.squared = np.empty(0)  # (K,) their squared distances

    @property
    def n_worlds(self) -> int:
        """W: 1 without world labels, else the largest label plus one."""
        return 1 if self.world is None else int(self.world.max(initial=-1)) + 1

    def moved(self, positions: np.ndarray) -> Proximity:
        """The same vehicles (and worlds) at new (m, D) positions: their searches filter the
        pairs of the last tree search (this pose's or its origin's) when those cover them."""
        return Proximity(positions, self.world, self if self.origin is None else self.origin)

    def pairs(self, radius: float, both: bool = False) -> np.ndarray:
        """(K, 2) pairs (i, j), i < j, of one world with ||p_i - p_j|| <= radius, sorted by i
        then j; both: each pair also as (j, i), all sorted by i then j."""
        if radius > self.radius:
            self.search(radius)
        kept = self.squared <= radius * radius
        pairs = np.compress(kept, self.found, axis=0)  # compress: faster than found[kept]
        if not both:
            return pairs
        m = len(self.positions)
        i, j = pairs[:, 0], pairs[:, 1]
        return column_pairs(np.sort(np.concatenate([i * m + j, j * m + i])), m)

    def smallest(self) -> np.ndarray:
        """(W,) the smallest distance between two vehicles of each world (inf: fewer than two)."""
        owner = None if self.world is None else self.world[self.found[:, 0]]
        smallest = np.sqrt(self.per_world(self.squared, owner))
        lonely = np.isinf(smallest)  # no pair within the search: ask a tree
        if lonely.any() and len(self.positions) > 1:
            smallest[lonely] = self.nearest_in(lonely)
        return smallest

    def per_world(self, values: np.ndarray, owner: np.ndarray | None) -> np.ndarray:
        """(W,) the smallest of the (K,) values in each world, by owner (inf: none)."""
        if owner is None:
            return np.array([np.min(values, initial=np.inf)])
        result = np.full(self.n_worlds, np.inf)
        np.minimum.at(result, owner, values)
        return result

    def search(self, radius: float) -> None:
        """Find the pairs within `radius`: among all pairs of each world for small worlds
        (`blocks`), in the origin's pairs if they cover them, else in a tree of these positions
        (then within radius (1 + SKIN))."""
        cover = self.within_blocks() if self.blocks() is not None else self.covering(radius)
        if cover is None:  # a tree of its own, reaching SKIN farther: it becomes an origin
            radius *= 1.0 + SKIN
            tree = kd_tree(self.points())
            found = tree.query_pairs(radius, output_type="ndarray")  # i < j
            m = len(self.positions)
            cover, self.origin = column_pairs(np.sort(found[:, 0] * m + found[:, 1]), m), None
        gap = np.take(self.positions, cover[:, 1], axis=0)  # take: faster than [cover[:, 1]]
        gap -= np.take(self.positions, cover[:, 0], axis=0)
        squared = squared_norms(gap)  # as the tree sums them (its world term adds 0)
        kept = squared <= radius * radius
        self.found = np.compress(kept, cover, axis=0)
        self.squared, self.radius = squared[kept], radius

    def covering(self, radius: float) -> np.ndarray | None:
        """The origin's pairs when they hold every pair within `radius` here: a pair closer
        than radius now was closer than radius + 2 max ||moved|| there (None: they do not)."""
        if self.origin is None or self.origin.positions.shape != self.positions.shape:
            return None  # no origin, or other vehicles
        moved = self.positions - self.origin.positions
        reach = radius + 2.0 * np.sqrt(np.max(squared_norms(moved), initial=0.0))
        reach += MARGIN * (1.0 + reach)
        if reach > self.origin.radius:
            return None
        return self.origin.found

    def points(self) -> np.ndarray:
        """(m, D) positions, or (m, D + 1) with the world coordinate."""
        if self.world is None:
            return self.positions
        return np.column_stack([self.positions, self.world * APART])

    def nearest_in(self, worlds: np.ndarray) -> np.ndarray:
        """(w,) smallest distance within each of the worlds flagged in (W,) `worlds`."""
        blocks = self.blocks()
        if blocks is not None:
            return nearest_in_blocks(blocks[worlds])
        points = self.points()
        chosen = np.ones(len(points), dtype=bool) if self.world is None else worlds[self.world]
        distances, _ = kd_tree(points).query(points[chosen], k=2)
        nearest = np.asarray(distances)[:, 1]  # asarray: no copy, types the array
        owner = None if self.world is None else self.world[chosen]
        return self.per_world(np.where(nearest < APART, nearest, np.inf), owner)[worlds]

    def within_blocks(self) -> np.ndarray:
        """(K, 2) every pair of one world, i < j, sorted by i then j (worlds of `blocks`)."""
        worlds = self.n_worlds
        return pairs_of_blocks(worlds, len(self.positions) // worlds)

    def blocks(self) -> np.ndarray | None:
        """(W, m, D) positions when there are W worlds of m <= DENSE vehicles (one world
        without labels; with labels, rows world-major: a batch's), else None."""
        if self.world is None:
            return self.positions[None] if len(self.positions) <= DENSE else None
        worlds = self.n_worlds
        m = len(self.positions) // worlds
        if m > DENSE or worlds * m != len(self.positions):
            return None
        if not np.array_equal(self.world, np.repeat(np.arange(worlds), m)):
            return None
        return self.positions.reshape(worlds, m, -1)


def kd_tree(points: np.ndarray) -> Any:
    """A KD-tree of (m, k) points (scipy.spatial loads only when a tree is built: ~0.1 s)."""
    from scipy.spatial import cKDTree

    return cKDTree(points, balanced_tree=False)


@functools.lru_cache(maxsize=16)
def pairs_of_blocks(worlds: int, m: int) -> np.ndarray:
    """(worlds m (m - 1) / 2, 2) every pair (i, j), i < j, within each of `worlds` world-major
    blocks of m rows, sorted by i then j (read-only: shared by every pose of that shape)."""
    i, j = np.triu_indices(m, 1)
    first = (np.arange(worlds) * m)[:, None]
    pairs = np.column_stack([(first + i).ravel(), (first + j).ravel()]).astype(np.intp)
    pairs.flags.writeable = False
    return pairs


def nearest_in_blocks(blocks: np.ndarray) -> np.ndarray:
    """(w, m, D) worlds -> (w,) the smallest distance between two vehicles of each (inf: fewer
    than two), over all pairs (`pairs_of_blocks`): sqrt of the least squared distance summed as
    a tree sums it, so the tree's own figure."""
    worlds, m, dims = blocks.shape
    if m < 2:
        return np.full(worlds, np.inf)
    flat, pairs = blocks.reshape(-1, dims), pairs_of_blocks(worlds, m)
    squared = squared_norms(flat[pairs[:, 1]] - flat[pairs[:, 0]]).reshape(worlds, -1)
    return np.sqrt(squared.min(axis=1))


def column_pairs(keys: np.ndarray, m: int) -> np.ndarray:
    """(K,) keys i * m + j -> (K, 2) pairs (i, j)."""
    return np.column_stack(np.divmod(keys, m)).astype(np.intp, copy=False)
