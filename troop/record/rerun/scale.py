"""How much of a large troop the `.rrd` draws, so that the viewer opens it: a troop of m
vehicles is drawn as a troop of VIEW_VEHICLES would be. Every pose and every cost vector stay in
run.mcap (the source of truth); troops of up to VIEW_VEHICLES keep every step and every trail.

- the vehicles (`/world/vehicles`, `/heading`) at every k-th step and at the final pose, with
  k = `record.every`, or ceil(m / VIEW_VEHICLES) when it is null;
- trails (`/world/trails`) of every j-th vehicle, j = ceil(m / VIEW_VEHICLES), joining the poses
  drawn: at most VIEW_VEHICLES trails (a software renderer draws some 500,000 segments, not the
  2,000,000 of 10,000 vehicles over 200 drawn steps).

Everything per step is sent in blocks (`block_full`) of `record.block_steps` steps; to a file
alone (no live viewer) a block takes more steps while they hold less than BLOCK_BYTES (poses,
cost vectors and what the optional layers keep): a send costs about 0.3 ms whatever it holds,
so a small troop's run goes in one or a few blocks; with 8 cost vehicles at N = 72 (25 B a
vehicle and 1,160 B a cost vehicle a step in the plane), a block is `block_steps` steps from
about 6,400 vehicles on.
"""

from __future__ import annotations

import numpy as np

from troop.config.schema import RecordConfig, Viewer

VIEW_VEHICLES = 1000
BLOCK_BYTES = 8 * 2**20  # a block for a file alone takes steps until they hold this much


def stride(n_vehicles: int) -> int:
    """ceil(m / VIEW_VEHICLES): 1 for a troop of up to VIEW_VEHICLES."""
    return max(1, -(-n_vehicles // VIEW_VEHICLES))


def pose_every(every: int | None, n_vehicles: int) -> int:
    """k: the vehicles are drawn at steps 0, k, 2k, ... (and the final pose)."""
    return stride(n_vehicles) if every is None else every


def trailed(n_vehicles: int) -> np.ndarray:
    """(t,) the vehicles whose trails are drawn: 0, j, 2j, ..."""
    return np.arange(0, n_vehicles, stride(n_vehicles))


def filled_to(record: RecordConfig, block_bytes: int = BLOCK_BYTES) -> int:
    """What a block fills up to: `block_bytes` to a file alone, 0 (exactly `block_steps`
    steps) with a live viewer, which should see the run as it goes."""
    return block_bytes if record.viewer is Viewer.none else 0


def block_full(steps: int, held: int, block_steps: int, block_bytes: int) -> bool:
    """Whether `steps` held steps of `held` bytes make a block: at least `block_steps` of them
    holding at least `block_bytes` (0: exactly `block_steps`)."""
    return steps >= block_steps and held >= block_bytes


def block_steps_bound(block_steps: int, step_bytes: int, block_bytes: int) -> int:
    """The most steps a block holds when each held step takes at least `step_bytes`."""
    return max(block_steps, -(-block_bytes // max(step_bytes, 1)))
