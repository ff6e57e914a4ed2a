"""How much of a large troop the `.rrd` draws, so that the viewer opens it: a troop of m
vehicles is drawn as a troop of VIEW_VEHICLES would be. Every pose and every cost vector stay in
run.mcap (the source of truth); troops of up to VIEW_VEHICLES keep every step and every trail.

- the vehicles (`/world/vehicles`, `/heading`) at every k-th step and at the final pose, with
  k = `record.every`, or ceil(m / VIEW_VEHICLES) when it is null;
- trails (`/world/trails`) of every j-th vehicle, j = ceil(m / VIEW_VEHICLES), joining the poses
  drawn: at most VIEW_VEHICLES trails (a software renderer draws some 500,000 segments, not the
  2,000,000 of 10,000 vehicles over 200 drawn steps).
"""

from __future__ import annotations

import numpy as np

VIEW_VEHICLES = 1000


def stride(n_vehicles: int) -> int:
    """ceil(m / VIEW_VEHICLES): 1 for a troop of up to VIEW_VEHICLES."""
    return max(1, -(-n_vehicles // VIEW_VEHICLES))


def pose_every(every: int | None, n_vehicles: int) -> int:
    """k: the vehicles are drawn at steps 0, k, 2k, ... (and the final pose)."""
    return stride(n_vehicles) if every is None else every


def trailed(n_vehicles: int) -> np.ndarray:
    """(t,) the vehicles whose trails are drawn: 0, j, 2j, ..."""
    return np.arange(0, n_vehicles, stride(n_vehicles))
