"""What each vehicle knows of the obstacles and of the other vehicles (the `sensing` group).

- `full` (range null, no noise): every vehicle plans with every obstacle at its true centre and
  sees every other vehicle, as in the paper's experiments.
- With a range, eq. (13): vehicle i senses obstacle j at step k when ||p_i - x_j|| <= range;
  M_l[i, j] = 1 is the binary local map (logged). `memory` says what a vehicle plans with: `none`
  the obstacles in range now, `own` every obstacle it has sensed so far, `shared` every obstacle
  any vehicle of the troop has sensed so far (the paper's common map, built from sensory data).
- Noise (`position_noise` sigma > 0): a sighting is the true centre plus N(0, sigma^2 I), one draw
  per sighting in (vehicle, obstacle) order from the `sensing` stream. The estimate of a static
  obstacle is the mean of the n sightings its memory holds (this step's alone with memory none),
  sigma_est = sigma / sqrt(n); of a moving one, the mean of its latest step's sightings. Its peak
  is widened to v' = sqrt(v^2 + k sigma_est^2), k = `widening`: with k = 2, v' is the width of the
  peak exp(-d^2/v^2) blurred by the estimate's error N(0, sigma_est^2 I) (its height kept).
- Moving obstacles in view are predicted like neighbours: the estimate plus its displacement since
  the step before (when seen at both; the peak widened with that prediction's sigma,
  sqrt(4 sigma_k^2 + sigma_(k-1)^2)); a remembered obstacle out of view stays where it was last
  seen, with that sighting's sigma (its uncertainty does not grow while out of view).

Arrays: positions (m, D), centres (n, D), per-vehicle knowledge (m, n).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from troop.config.schema import SensingConfig, SensingMemory
from troop.core.proximity import Proximity
from troop.core.world import Obstacles

INDEX_FROM = 64  # obstacles: from this many on, (vehicle, obstacle) pairs come from KD-trees


@dataclass(frozen=True)
class KnownObstacles:
    """The obstacles each vehicle plans with at one step, and the estimates it uses."""

    known: np.ndarray | None  # (m, n) bool: vehicle i plans with obstacle j (None: all)
    centres: np.ndarray  # (n, D) the troop's estimates, or (m, n, D) each vehicle's
    widths: np.ndarray  # (n,) or (m, n) v_i, widened by the estimate's uncertainty
    weights: np.ndarray  # (n,) c_i

    def within(
        self, positions: np.ndarray, radius: float, cutoff: float | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Known pairs (owner, obstacle), sorted by vehicle then obstacle: all of them, or with
        a cutoff those whose centre is nearer than radius + cutoff * v to the vehicle."""
        m, n = len(positions), len(self.weights)
        if cutoff is None:
            known = np.ones((m, n), dtype=bool) if self.known is None else self.known
            owner, peak = np.nonzero(known)
            return owner, peak
        owner, peak = close_pairs(positions, self.centres, radius + cutoff * self.widths)
        if self.known is not None:
            kept = self.known[owner, peak]
            owner, peak = owner[kept], peak[kept]
        return owner, peak

    def pair_values(self, values: np.ndarray, owner: np.ndarray, peak: np.ndarray) -> np.ndarray:
        """(n,) or (m, n) values at the pairs -> (K,)."""
        return values[peak] if values.ndim == 1 else values[owner, peak]

    def peaks(
        self, owner: np.ndarray, peak: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pairs' peaks: centres (K, D), widths (K,), weights (K,)."""
        centres = self.centres[peak] if self.centres.ndim == 2 else self.centres[owner, peak]
        return centres, self.pair_values(self.widths, owner, peak), self.weights[peak]


@dataclass(frozen=True)
class Perception:
    """What the troop perceives at step k: the planner's input besides the poses."""

    obstacles: KnownObstacles
    in_range: np.ndarray | None  # (m, n) bool M_l of eq. (13) (all True without a range);
    # None with full knowledge
    neighbour_range: float | None  # another vehicle is seen within this distance (None: all)
    proximity: Proximity | None = None  # the pair searches over the poses (None: the planner's
    # own, one world)


class Sensor(Protocol):
    def observe(self, k: int, positions: np.ndarray, obstacles: Obstacles) -> Perception:
        """Sense the obstacles (true centres at step k) from the (m, D) positions."""
        ...


def pairs_within(
    positions: np.ndarray, centres: np.ndarray, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate (vehicle, obstacle) pairs at most `reach` (a little more) apart, sorted by
    vehicle then obstacle, from two KD-trees: for exact filtering by the caller."""
    from scipy.spatial import cKDTree  # loads only when trees are built (~0.1 s)

    found = cKDTree(positions).sparse_distance_matrix(
        cKDTree(centres), reach * (1 + 1e-9) + 1e-12, output_type="ndarray"
    )
    order = np.lexsort((found["j"], found["i"]))
    return found["i"][order].astype(np.intp), found["j"][order].astype(np.intp)


def close_pairs(
    positions: np.ndarray, centres: np.ndarray, reach: float | np.ndarray, closed: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(vehicle, obstacle) pairs with ||p_i - x_j|| < reach (<= when `closed`), sorted by
    vehicle then obstacle. centres (n, D) or (m, n, D); reach a number, (n,) or (m, n). From
    INDEX_FROM obstacles on, common centres are looked up with KD-trees (candidates, then the
    same exact test as over all pairs)."""
    compare = np.less_equal if closed else np.less
    if centres.ndim == 2 and len(centres) >= INDEX_FROM:
        owner, peak = pairs_within(positions, centres, float(np.max(reach)))
        gap = positions[owner] - centres[peak]
        limit = np.broadcast_to(reach, (len(positions), len(centres)))[owner, peak]
        kept = compare(np.einsum("kd,kd->k", gap, gap), limit**2)
        return owner[kept], peak[kept]
    gap = positions[:, None, :] - centres
    owner, peak = np.nonzero(compare(np.einsum("mnk,mnk->mn", gap, gap), np.square(reach)))
    return owner, peak


def in_range(positions: np.ndarray, centres: np.ndarray, reach: float) -> np.ndarray:
    """(m, n) bool: ||p_i - x_j|| <= reach (M_l, eq. 13)."""
    owner, peak = close_pairs(positions, centres, reach, closed=True)
    result = np.zeros((len(positions), len(centres)), dtype=bool)
    result[owner, peak] = True
    return result


def exact(obstacles: Obstacles) -> Perception:
    """Every vehicle knows every obstacle at these centres and sees every other vehicle."""
    known = KnownObstacles(None, obstacles.centres, obstacles.widths, obstacles.weights)
    return Perception(known, None, None)


class FullKnowledge:
    """Every vehicle knows every obstacle exactly (moving ones predicted one step ahead)."""

    def __init__(self, moving: bool) -> None:
        self.moving = moving
        self.previous: np.ndarray | None = None  # (n, D) centres at the step before

    def observe(self, k: int, positions: np.ndarray, obstacles: Obstacles) -> Perception:
        if not self.moving:
            return exact(obstacles)
        centres = obstacles.centres
        if self.previous is not None:
            centres = centres + (centres - self.previous)
        self.previous = obstacles.centres
        return exact(replace(obstacles, centres=centres))


class RangeSensing:
    """Sightings within a range (or of every obstacle), with memory, noise and prediction.

    The memory has one holder per vehicle (memory none or own) or one for the troop (shared):
    arrays (H, n) and (H, n, D).
    """

    def __init__(
        self,
        config: SensingConfig,
        n_vehicles: int,
        obstacles: Obstacles,
        moving: bool,
        rng: np.random.Generator,
    ) -> None:
        self.config, self.moving, self.rng = config, moving, rng
        holders = 1 if config.memory is SensingMemory.shared else n_vehicles
        n, dims = obstacles.centres.shape
        self.seen = np.zeros((holders, n), dtype=bool)  # sensed at some step so far
        self.count = np.zeros((holders, n))  # sightings held (static obstacles)
        self.sums = np.zeros((holders, n, dims))  # their sum
        self.estimate = np.zeros((holders, n, dims))  # the latest estimate of each centre
        self.sigma = np.zeros((holders, n))  # sigma_est of what is planned (estimate or prediction)
        self.estimate_sigma = np.zeros((holders, n))  # of the latest estimate (moving obstacles)
        self.last_step = np.full((holders, n), -2)  # step of the latest sighting

    def observe(self, k: int, positions: np.ndarray, obstacles: Obstacles) -> Perception:
        config = self.config
        if config.range is None:
            local = np.ones((len(positions), len(obstacles)), dtype=bool)
        else:
            local = in_range(positions, obstacles.centres, config.range)
        count, sums = self.sightings(local, obstacles.centres)
        now = count > 0
        self.seen |= now
        if self.moving:
            planned = self.track(k, now, count, sums, obstacles.centres)
        else:
            planned = self.accumulate(now, count, sums, obstacles.centres)
        held = now if config.memory is SensingMemory.none else self.seen
        known = np.array(np.broadcast_to(held, local.shape))
        widths = self.widened(obstacles.widths)
        view = KnownObstacles(known, common(planned), common(widths), obstacles.weights)
        return Perception(view, local, config.neighbour_range)

    def sightings(self, local: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """This step's sightings pooled per holder: counts (H, n) and sums of centres (H, n, D)."""
        owner, peak = np.nonzero(local)
        seen = centres[peak]
        if self.config.position_noise > 0:
            seen = seen + self.config.position_noise * self.rng.standard_normal(seen.shape)
        holders, n = self.seen.shape
        holder = owner if holders > 1 else np.zeros_like(owner)
        flat = holder * n + peak
        count = np.bincount(flat, minlength=holders * n).reshape(holders, n).astype(float)
        sums = np.stack(
            [np.bincount(flat, seen[:, d], holders * n) for d in range(centres.shape[1])], -1
        ).reshape(holders, n, centres.shape[1])
        return count, sums

    def accumulate(
        self, now: np.ndarray, count: np.ndarray, sums: np.ndarray, centres: np.ndarray
    ) -> np.ndarray:
        """Static obstacles: the mean of the sightings held -> (H, n, D) estimates."""
        if self.config.position_noise == 0:
            return centres[None]  # exact: no averaging, the same for every holder
        if self.config.memory is not SensingMemory.none:
            count, sums = self.count + count, self.sums + sums
            self.count, self.sums = count, sums
        held = count > 0
        mean = sums / np.where(held, count, 1.0)[..., None]
        self.estimate = np.where(held[..., None], mean, self.estimate)
        self.sigma = np.where(held, self.config.position_noise / np.sqrt(np.maximum(count, 1)), 0)
        return self.estimate

    def track(
        self, k: int, now: np.ndarray, count: np.ndarray, sums: np.ndarray, centres: np.ndarray
    ) -> np.ndarray:
        """Moving obstacles: the latest step's mean, plus its displacement when seen at k - 1
        and k; out of view, where last seen -> (H, n, D) planned centres."""
        if self.config.position_noise == 0:
            latest = np.broadcast_to(centres, self.estimate.shape)
        else:
            latest = sums / np.where(now, count, 1.0)[..., None]
        follow = (now & (self.last_step == k - 1))[..., None]
        velocity = np.where(follow, latest - self.estimate, 0.0)  # 0 unless seen at k - 1
        self.estimate = np.where(now[..., None], latest, self.estimate)
        noise = self.config.position_noise / np.sqrt(np.maximum(count, 1))
        # the prediction 2 m_k - m_(k-1) has variance 4 sigma_k^2 + sigma_(k-1)^2
        predicted = np.sqrt(4.0 * noise**2 + self.estimate_sigma**2)
        self.estimate_sigma = np.where(now, noise, self.estimate_sigma)
        self.sigma = np.where(follow[..., 0], predicted, self.estimate_sigma)
        self.last_step = np.where(now, k, self.last_step)
        return self.estimate + velocity

    def widened(self, widths: np.ndarray) -> np.ndarray:
        """v' = sqrt(v^2 + k sigma_est^2): (H, n), or the true (n,) widths without noise."""
        if self.config.position_noise == 0:
            return widths
        return np.sqrt(widths**2 + self.config.widening * self.sigma**2)


def common(values: np.ndarray) -> np.ndarray:
    """(1, n, ...) values of one holder -> (n, ...), the same for every vehicle; else as is."""
    return values[0] if values.ndim >= 2 and len(values) == 1 else values


def make_sensor(
    config: SensingConfig,
    n_vehicles: int,
    obstacles: Obstacles,
    moving: bool,
    rng: np.random.Generator,
) -> Sensor:
    """Full knowledge when `config` is `full`, else range sensing."""
    if config.full:
        return FullKnowledge(moving)
    return RangeSensing(config, n_vehicles, obstacles, moving, rng)
