"""Per-vehicle metrics gathered pose by pose (`VehicleTally.add`), the log streamed: memory
grows with the vehicles (and obstacles), never with the steps (definitions: pipelines.metrics).

Sums are accumulated pose by pose, as numpy sums a (K, m) array over its first axis (m > 1):
the figures of the whole arrays, bit for bit.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pipelines.read import LogError, LoggedPose, LogHead, unpacked

STUCK_WINDOW = 100  # steps
STUCK_PROGRESS = 1.0  # distance units
SLACK = 1e-9  # the safe-distance shift leaves pairs at safe_distance up to rounding
ALL_PAIRS = 64  # up to this many vehicles the nearest one is found among all pairs (faster)
CLEARANCE_GAPS = 1 << 21  # (vehicle, obstacle) gaps per block: about 100 MiB of temporaries


@dataclass(frozen=True)
class StuckRule:
    window: int = STUCK_WINDOW
    progress: float = STUCK_PROGRESS


def nearest_neighbour(positions: np.ndarray) -> np.ndarray:
    """(m, D) -> (m,) distance to the nearest other vehicle (inf for a lone one): among all
    pairs up to ALL_PAIRS vehicles, else by a KD-tree; measured alike (`squared`), so the two
    give the same bits."""
    m = len(positions)
    if m < 2:
        return np.full(m, np.inf)
    return nearest_among_pairs(positions) if m <= ALL_PAIRS else nearest_by_tree(positions)


def nearest_among_pairs(positions: np.ndarray) -> np.ndarray:
    """(m, D), m >= 2 -> (m,): the (m, m) squared distances, their smallest off the diagonal."""
    squares = squared(positions[:, None] - positions[None])
    squares[np.diag_indices(len(positions))] = np.inf
    return np.sqrt(squares.min(axis=1))


def nearest_by_tree(positions: np.ndarray) -> np.ndarray:
    """(m, D), m >= 2 -> (m,): each vehicle's nearest other one found by a KD-tree (a
    coinciding one: at 0, whichever it names), the distance to it measured by `squared`."""
    from scipy.spatial import cKDTree  # loads only when a tree is built (~0.1 s)

    nearest = np.asarray(cKDTree(positions).query(positions, k=2)[1])[:, 1]  # [0]: itself
    return np.sqrt(squared(positions - positions[nearest]))


def squared(gaps: np.ndarray) -> np.ndarray:
    """(..., D) -> (...): g_0^2 + g_1^2 (+ g_2^2), summed in that order (as scipy's KD-tree
    sums them)."""
    total = gaps[..., 0] * gaps[..., 0]
    for d in range(1, gaps.shape[-1]):
        total = total + gaps[..., d] * gaps[..., d]
    return total


def clearance(positions: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """(m, D) positions, (n, D) centres -> (m,) distance to the nearest obstacle centre in its
    widths v_i, in blocks of vehicles (never all (m, n) gaps of a large troop at once)."""
    if len(centres) == 0:
        return np.full(len(positions), np.inf)
    block = max(1, CLEARANCE_GAPS // len(centres))
    return np.concatenate(
        [
            (np.linalg.norm(positions[i : i + block, None] - centres, axis=-1) / widths).min(-1)
            for i in range(0, len(positions), block)
        ]
    )


def heading_change(previous: np.ndarray, current: np.ndarray) -> np.ndarray:
    """(m,) |turn| between two poses' headings, in [0, pi]: (m,) angles, wrapped across the
    +-pi seam; (m, 3) unit vectors, the angle between them (atan2 of |a x b| and a . b, exact
    near 0 and pi where arccos of the dot product is not)."""
    if current.ndim == 1:
        return np.abs(np.angle(np.exp(1j * (current - previous))))
    sine = np.linalg.norm(np.cross(previous, current), axis=-1)
    return np.arctan2(sine, np.einsum("ij,ij->i", previous, current))


def step_reach(head: LogHead) -> np.ndarray:
    """(m,) lambda_i (1 + f): how near its goal a vehicle's own steps bring it (f: the
    perturbation's fraction, 0 when it is off or not logged)."""
    perturbation = head.config.get("planner", {}).get("perturbation", {})
    fraction = perturbation.get("fraction", 0.0) if perturbation.get("enabled") else 0.0
    return head.world_array("vehicle_step") * (1.0 + fraction)


class VehicleTally:
    """`add` every logged pose in order, then `table`: one row per vehicle."""

    def __init__(self, head: LogHead, rule: StuckRule) -> None:
        w = head.world
        self.head, self.rule = head, rule
        self.targets = head.targets
        self.tolerance = w["goal_tolerance"]
        self.widths = head.world_array("obstacle_widths")
        self.static_centres = head.points("obstacle_centres")  # (n, D)
        self.reach = None if self.tolerance is not None else step_reach(head)
        self.window: deque[np.ndarray] = deque(maxlen=rule.window + 1)  # the last distances
        self.poses = 0
        self.previous: LoggedPose | None = None
        m, n = len(self.targets), len(self.widths)
        self.start = self.distance = np.zeros(m)  # distances to the goal at poses 0 and k
        self.arrival = np.full(m, -1)  # first pose within tolerance
        self.path = np.zeros(m)
        self.turn = np.zeros(m)  # |heading change| summed over the steps before arrival
        self.nearest = np.full(m, np.inf)
        self.below_safe = np.zeros(m, dtype=int)
        self.contacts = np.zeros(m, dtype=int)
        self.clearance = np.full(m, np.inf)
        self.in_core = np.zeros(m, dtype=int)
        self.first_sensed = np.full((m, n), -1)
        self.incomplete = np.zeros(m, dtype=int)  # steps planned with an incomplete map
        self.unplanned = np.zeros(m, dtype=int)  # this pose's, counted once a step follows it
        self.sensed = False

    def add(self, pose: LoggedPose) -> None:
        """Take pose k = self.poses."""
        p, k, w = pose.positions, self.poses, self.head.world
        if not np.isfinite(p).all():
            raise LogError(f"{self.head.path}: pose {k} has a position that is not finite")
        distance = np.linalg.norm(p - self.targets, axis=-1)
        if self.previous is None:
            self.start = distance
        else:
            self.path += np.linalg.norm(p - self.previous.positions, axis=-1)
            turn = heading_change(self.previous.headings, pose.headings)
            self.turn += np.where(self.arrival < 0, turn, 0.0)
            self.incomplete += self.unplanned
        if self.tolerance is not None:
            self.arrival[(distance <= self.tolerance) & (self.arrival < 0)] = k
        nearest = nearest_neighbour(p)
        self.nearest = np.minimum(self.nearest, nearest)
        self.below_safe += nearest < w["safe_distance"] - SLACK
        self.contacts += nearest < 2 * w["vehicle_radius"]
        centres = self.static_centres if pose.centres is None else pose.centres
        clear = clearance(p, centres, self.widths)
        self.clearance = np.minimum(self.clearance, clear)
        self.in_core += clear < w["core_radius"]
        if pose.sensing is not None:
            self.add_sensing(pose.sensing, k)
        self.window.append(distance)
        self.previous, self.distance, self.poses = pose, distance, k + 1

    def add_sensing(self, sensing: Any, k: int) -> None:
        """M_l and the known obstacles at pose k (the known map counts from the next pose on: a
        final pose plans nothing)."""
        m, n = self.first_sensed.shape
        in_range = unpacked(sensing.in_range, m, n)
        self.first_sensed[in_range & (self.first_sensed < 0)] = k
        known = unpacked(sensing.known, m, n)
        self.unplanned = (known.sum(axis=1) < n) & (self.arrival < 0)
        self.sensed = True

    @property
    def steps(self) -> int:
        """K, the number of steps taken."""
        return self.poses - 1

    def stuck(self, arrived: np.ndarray) -> np.ndarray:
        """(m,) away from the goal and < rule.progress closer over the last window. Away: not
        arrived with a goal tolerance; without one, farther than lambda_i (1 + f) at every pose
        of the window. A run shorter than the window says nothing: no vehicle is stuck in it."""
        if self.steps < self.rule.window:
            return np.zeros(len(arrived), dtype=bool)
        window = np.stack(self.window)
        away = ~arrived if self.reach is None else (window > self.reach).all(axis=0)
        return away & (window[0] - window[-1] < self.rule.progress)

    def sensing_columns(self) -> dict[str, Any]:
        """The obstacles each vehicle sensed itself, the first pose it sensed each (-1: never),
        its steps planned with an incomplete map."""
        m = len(self.targets)
        if not self.sensed:  # full knowledge: every obstacle known at every step, none sensed
            return {
                "obstacles_sensed": np.full(m, np.nan),
                "first_sensed": [None] * m,
                "steps_incomplete_map": np.zeros(m, dtype=int),
            }
        return {
            "obstacles_sensed": (self.first_sensed >= 0).sum(axis=1),
            "first_sensed": self.first_sensed.tolist(),
            "steps_incomplete_map": self.incomplete,
        }

    def discovery_steps(self) -> list[int | None] | None:
        """Per obstacle, the first pose at which any vehicle sensed it (None: never); None
        without sensing."""
        if not self.sensed:
            return None
        first = np.where(self.first_sensed >= 0, self.first_sensed, self.poses).min(axis=0)
        return [int(k) if k < self.poses else None for k in first]

    def table(self) -> pd.DataFrame:
        """One row per vehicle with every per-vehicle metric."""
        w = self.head.world
        arrived = self.arrival >= 0
        moving = np.where(arrived, self.arrival, self.steps)
        straight = np.maximum(self.start - (w["goal_tolerance"] or 0.0), 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(arrived & (straight > 0), self.path / straight, np.nan)
            heading_change = self.turn / moving
        return pd.DataFrame(
            {
                "vehicle": np.arange(len(self.targets)),
                "group": w["vehicle_group"],
                "goal": w["vehicle_goal"],
                "arrived": arrived,
                "steps_to_arrive": np.where(arrived, self.arrival, np.nan),
                "path_length": self.path,
                "straight_line": straight,
                "path_ratio": ratio,
                "final_distance": self.distance,
                "min_separation": finite_or_nan(self.nearest),
                "steps_below_safe": self.below_safe,
                "contacts": self.contacts,
                "min_clearance": finite_or_nan(self.clearance),
                "steps_in_core": self.in_core,
                "mean_heading_change": heading_change,
                "stuck": self.stuck(arrived),
                **self.sensing_columns(),
            }
        )


def finite_or_nan(values: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(values), values, np.nan)
