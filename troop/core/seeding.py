"""One independent random stream per purpose, all from the run's seed.

Each purpose has a fixed spawn key, so drawing more or fewer numbers for one purpose (another
obstacle count, say) leaves every other stream as it was.
"""

from __future__ import annotations

import numpy as np

PURPOSES = ("obstacles", "speeds", "perturbation", "layout", "obstacle_motion", "sensing", "escape")


def stream(seed: int, purpose: str) -> np.random.Generator:
    """The generator for `purpose` (one of PURPOSES; new purposes go at the end)."""
    key = PURPOSES.index(purpose)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key,)))
