"""Behaviours applied after the planner's step: perturbation (Steps 13-14) and the
reactive safe-distance rule (Steps 8-12): troop's all-pairs split shift and the pseudo-code's
consecutive pairs."""

from __future__ import annotations

import numpy as np

from troop.config.schema import PerturbationConfig, PerturbationSide
from troop.core.geometry import unit_vectors
from troop.core.proximity import Proximity
from troop.core.space import sphere_points


def draw_perturbation(
    rng: np.random.Generator, steps: np.ndarray, config: PerturbationConfig
) -> tuple[np.ndarray, np.ndarray]:
    """(m,) step lengths lambda_i -> (m,) perturbation lengths and (m,) angle offsets.

    one_sided: dl = f lambda U, dtheta = 2 pi U;  symmetric: dl = f lambda (2U - 1),
    dtheta = 2 pi (2U - 1);  U ~ U[0, 1). Both draws happen for every vehicle every step, so the
    stream does not depend on which vehicles have arrived.
    """
    return perturbation_of(rng.random((2, len(steps))), steps, config)


def perturbation_steps(
    rng: np.random.Generator, headings: np.ndarray, steps: np.ndarray, config: PerturbationConfig
) -> np.ndarray | None:
    """(m, D) every vehicle's perturbation (Steps 13-14), or None when it is off (the draws are
    made either way). In the plane dl along the heading turned by dtheta (`draw_perturbation`);
    in 3-D dl (the same rule, from the first of three draws) along a direction uniform on the
    sphere (`sphere_points` of the other two)."""
    if headings.ndim == 1:
        extra, offsets = draw_perturbation(rng, steps, config)
        return extra[:, None] * unit_vectors(headings + offsets) if config.enabled else None
    u = rng.random((3, len(steps)))
    if not config.enabled:
        return None
    return perturbation_lengths(u[0], steps, config)[:, None] * sphere_points(u[1:])


def signed(u: np.ndarray, config: PerturbationConfig) -> np.ndarray:
    """Draws U ~ U[0, 1) as the side says: U (one_sided) or 2U - 1 (symmetric)."""
    return 2.0 * u - 1.0 if config.side is PerturbationSide.symmetric else u


def perturbation_lengths(
    u: np.ndarray, steps: np.ndarray, config: PerturbationConfig
) -> np.ndarray:
    """(m,) dl = f lambda_i U (one_sided) or f lambda_i (2U - 1) (symmetric) of (m,) draws U."""
    return config.fraction * steps * signed(u, config)


def perturbation_of(
    u: np.ndarray, steps: np.ndarray, config: PerturbationConfig
) -> tuple[np.ndarray, np.ndarray]:
    """`draw_perturbation` of the (2, m) draws U already made (many worlds' side by side)."""
    return perturbation_lengths(u[0], steps, config), 2.0 * np.pi * signed(u[1], config)


def safe_distance_shift(
    positions: np.ndarray,
    movable: np.ndarray,
    safe_distance: float,
    proximity: Proximity | None = None,
) -> np.ndarray:
    """Shift apart every pair closer than `safe_distance` (Step 10), all pairs at once.

    Positions (m, D), movable (m,); pairs of one world only, from `proximity` over these
    positions (None: a Proximity of their own, one world).
    A pair moves along the axis of its largest separation by the amount that makes the pair
    exactly `safe_distance` apart, s = sqrt(safe^2 - minor^2) - major (minor: the separation
    across that axis); each movable vehicle takes half of s (all of it when the other one cannot
    move). Coincident vehicles separate along x, the higher index toward +x.
    """
    if safe_distance <= 0.0 or len(positions) < 2:
        return positions
    proximity = Proximity(positions) if proximity is None else proximity
    pairs = proximity.pairs(safe_distance)
    if len(pairs) == 0:
        return positions
    i, j = pairs[:, 0], pairs[:, 1]
    diff = positions[j] - positions[i]  # (K, D) from i to j
    axis = np.argmax(np.abs(diff), axis=1)  # ties go to the lowest axis (x)
    rows = np.arange(len(pairs))
    major = np.abs(diff[rows, axis])
    others = np.abs(diff)
    others[rows, axis] = 0.0
    minor = np.hypot.reduce(others, axis=1)  # the separation across the axis
    close = np.hypot(major, minor) < safe_distance
    shift = np.sqrt(np.maximum(safe_distance**2 - minor**2, 0.0)) - major
    sign = np.where(diff[rows, axis] < 0.0, -1.0, 1.0)
    share_i, share_j = movable[i].astype(float), movable[j].astype(float)
    both = share_i + share_j
    share_i = np.divide(share_i, both, out=np.zeros_like(both), where=both > 0)
    share_j = np.divide(share_j, both, out=np.zeros_like(both), where=both > 0)
    amount = np.where(close, shift * sign, 0.0)
    moved = positions.copy()
    np.add.at(moved, (i, axis), -amount * share_i)
    np.add.at(moved, (j, axis), amount * share_j)
    return moved


def consecutive_pair_shift(
    positions: np.ndarray, movable: np.ndarray, safe_distance: float, shift: float
) -> np.ndarray:
    """The pseudo-code's Step 10 as written: for i = 0..m-2 in order, when
    ||x_i - x_{i+1}|| <= safe_distance, x_i alone moves `shift` along the axis of the larger
    separation, away from x_{i+1}.

    Positions (m, D), movable (m,): a vehicle parked at its goal is not moved (so Step 9's "while
    not both at their goal" holds whenever x_i moves). Pair i reads x_i and x_{i+1}, which no
    earlier pair moves (pair i-1 moves x_{i-1} alone), so every pair reads the positions as given
    and all are applied at once. Ties go to the lowest axis (x); a coincident pair moves x_i
    toward -x. safe_distance 0 switches the rule off.
    """
    if safe_distance <= 0.0 or len(positions) < 2:
        return positions
    diff = positions[1:] - positions[:-1]  # (m-1, D) from x_i to x_{i+1}
    close = (np.linalg.norm(diff, axis=1) <= safe_distance) & movable[:-1]
    rows = np.flatnonzero(close)
    axis = np.argmax(np.abs(diff[rows]), axis=1)
    away = np.where(diff[rows, axis] < 0.0, 1.0, -1.0)  # opposite to x_{i+1}
    moved = positions.copy()
    moved[rows, axis] += shift * away
    return moved
