"""Per-vehicle metrics gathered block of poses by block (`VehicleTally.add_all`), the log
streamed: memory grows with the vehicles (and obstacles), never with the steps (definitions:
pipelines.metrics). A block is `block_poses` poses, their temporaries about BLOCK_VALUES values.

Sums run pose after pose (`cumsum` from the total so far), as numpy sums a (K, m) array over
its first axis (m > 1): the figures of the whole arrays, bit for bit, for any split into blocks.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from itertools import islice
from typing import Any

import numpy as np
import pandas as pd

from pipelines.read import LogError, LoggedPose, LogHead, unpacked

STUCK_WINDOW = 100  # steps
STUCK_PROGRESS = 1.0  # distance units
SLACK = 1e-9  # the safe-distance shift leaves pairs at safe_distance up to rounding
ALL_PAIRS = 64  # up to this many vehicles the nearest one is found among all pairs (faster)
CLEARANCE_GAPS = 1 << 21  # (vehicle, obstacle) gaps per block: about 100 MiB of temporaries
BLOCK_VALUES = 1 << 16  # a block's largest temporary (pairs or gaps x D): about 0.5 MiB
BLOCK_POSES = 1024  # and at most this many poses (their messages are held meanwhile)


@dataclass(frozen=True)
class StuckRule:
    window: int = STUCK_WINDOW
    progress: float = STUCK_PROGRESS


def block_poses(m: int, n: int, dims: int) -> int:
    """How many poses of m vehicles among n obstacles a block holds (1 to BLOCK_POSES)."""
    pairs = m * m if m <= ALL_PAIRS else m
    return min(BLOCK_POSES, max(1, BLOCK_VALUES // (max(pairs, m * n, m) * dims)))


def nearest_neighbours(positions: np.ndarray) -> np.ndarray:
    """(P, m, D) poses -> (P, m) distance to the nearest other vehicle (inf for a lone one):
    among all pairs up to ALL_PAIRS vehicles, else by a KD-tree a pose; measured alike
    (`squared`), so the two give the same bits."""
    poses, m = positions.shape[:2]
    if m < 2:
        return np.full((poses, m), np.inf)
    if m <= ALL_PAIRS:
        return nearest_among_pairs(positions)
    return np.stack([nearest_by_tree(pose) for pose in positions])


def nearest_among_pairs(positions: np.ndarray) -> np.ndarray:
    """(..., m, D), m >= 2 -> (..., m): the (..., m, m) squared distances, their smallest off
    the diagonal."""
    squares = squared(positions[..., :, None, :] - positions[..., None, :, :])
    diagonal = np.arange(positions.shape[-2])
    squares[..., diagonal, diagonal] = np.inf
    return np.sqrt(squares.min(axis=-1))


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


def cumulative(total: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(m,) total + (S, m) rows added one after another: what S `+=` give, bit for bit."""
    return np.concatenate([total[None], rows]).cumsum(axis=0)[-1]


def step_reach(head: LogHead) -> np.ndarray:
    """(m,) lambda_i (1 + f): how near its goal a vehicle's own steps bring it (f: the
    perturbation's fraction, 0 when it is off or not logged)."""
    perturbation = head.config.get("planner", {}).get("perturbation", {})
    fraction = perturbation.get("fraction", 0.0) if perturbation.get("enabled") else 0.0
    return head.world_array("vehicle_step") * (1.0 + fraction)


class VehicleTally:
    """`add_all` the logged poses in order, then `table`: one row per vehicle."""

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
        self.unplanned = np.zeros(m, dtype=bool)  # the last pose's, counted once a step follows
        self.sensed = False

    def add_all(self, poses: Iterable[LoggedPose]) -> None:
        """Take every pose in order, `block_poses` at a time."""
        m, dims = self.targets.shape
        size = block_poses(m, len(self.widths), dims)
        remaining = iter(poses)
        while block := list(islice(remaining, size)):
            self.add(block)

    def add(self, block: list[LoggedPose]) -> None:
        """Take poses k = self.poses .. self.poses + P - 1, P = len(block) >= 1."""
        p = np.stack([pose.positions for pose in block])  # (P, m, D)
        finite = np.isfinite(p).all(axis=(1, 2))
        if not finite.all():
            k = self.poses + int(np.argmin(finite))
            raise LogError(f"{self.head.path}: pose {k} has a position that is not finite")
        w = self.head.world
        distance = np.linalg.norm(p - self.targets, axis=-1)  # (P, m)
        if self.previous is None:
            self.start = distance[0]
        before, through = self.arrivals(distance)
        self.add_steps(block, p, before)
        nearest = nearest_neighbours(p)  # (P, m)
        self.nearest = np.minimum(self.nearest, nearest.min(axis=0))
        self.below_safe += (nearest < w["safe_distance"] - SLACK).sum(axis=0)
        self.contacts += (nearest < 2 * w["vehicle_radius"]).sum(axis=0)
        clear = self.clearances(block, p)  # (P, m)
        self.clearance = np.minimum(self.clearance, clear.min(axis=0))
        self.in_core += (clear < w["core_radius"]).sum(axis=0)
        sensing = [pose.sensing for pose in block if pose.sensing is not None]
        if sensing:  # a log with sensing has it at every pose (pipelines.read)
            self.add_sensing(sensing, through)
        self.window.extend(distance)
        self.previous, self.distance = block[-1], distance[-1]
        self.poses += len(block)

    def arrivals(self, distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P, m) distances at the block's poses -> (P, m) arrived before each pose, and at or
        before it; the first pose within tolerance recorded as the arrival."""
        arrived = self.arrival >= 0
        if self.tolerance is None:
            never = np.zeros(distance.shape, dtype=bool)
            return never, never
        within = distance <= self.tolerance
        through = np.logical_or.accumulate(within, axis=0) | arrived
        first = through[-1] & ~arrived
        self.arrival[first] = self.poses + within.argmax(axis=0)[first]
        return np.concatenate([arrived[None], through[:-1]]), through

    def add_steps(self, block: list[LoggedPose], p: np.ndarray, before: np.ndarray) -> None:
        """Path lengths, and the turns of vehicles not arrived before a step, summed over the
        steps into the block's poses (pose 0 has none)."""
        headings = np.stack([pose.headings for pose in block])  # (P, m) or (P, m, 3)
        if self.previous is None:
            before = before[1:]
        else:
            p = np.concatenate([self.previous.positions[None], p])
            headings = np.concatenate([self.previous.headings[None], headings])
        if len(before) == 0:
            return
        self.path = cumulative(self.path, np.linalg.norm(np.diff(p, axis=0), axis=-1))
        rows = headings.shape[-1:] if headings.ndim == 3 else ()  # a heading's own shape
        turns = heading_change(
            headings[:-1].reshape(-1, *rows), headings[1:].reshape(-1, *rows)
        ).reshape(before.shape)
        self.turn = cumulative(self.turn, np.where(before, 0.0, turns))

    def clearances(self, block: list[LoggedPose], p: np.ndarray) -> np.ndarray:
        """(P, m) each vehicle's clearance at each pose of the block, every obstacle where it
        is at that pose (static ones: every pose's vehicles at once)."""
        if all(pose.centres is None for pose in block):
            flat = p.reshape(-1, p.shape[-1])
            return clearance(flat, self.static_centres, self.widths).reshape(p.shape[:2])
        return np.stack(
            [
                clearance(
                    q, self.static_centres if pose.centres is None else pose.centres, self.widths
                )
                for q, pose in zip(p, block, strict=True)
            ]
        )

    def add_sensing(self, sensing: list[Any], through: np.ndarray) -> None:
        """M_l and the known obstacles at the block's poses; a vehicle not arrived by a pose
        plans its next step with that pose's known map (a final pose plans nothing)."""
        m, n = self.first_sensed.shape
        in_range = np.stack([unpacked(message.in_range, m, n) for message in sensing])
        seen = in_range.any(axis=0) & (self.first_sensed < 0)
        self.first_sensed[seen] = self.poses + in_range.argmax(axis=0)[seen]
        known = np.stack([unpacked(message.known, m, n) for message in sensing])
        unplanned = (known.sum(axis=2) < n) & ~through  # (P, m)
        self.incomplete += self.unplanned + unplanned[:-1].sum(axis=0)
        self.unplanned = unplanned[-1]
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
