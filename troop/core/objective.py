"""The tuning objective: the success rate first, then the mean path ratio, as one number.

Over R runs (S scenarios x n seeds, the same n on each: the mean of the S success rates is the
pooled rate k/R), the success rate s moves in steps of 1/R. The path term p = r / (1 + r) of the
mean path ratio r >= 0 lies in [0, 1) and grows with r (r = inf: p = 1, the worst). The objective

    J = s - p / (2 R)

is then exactly lexicographic: two trials with different success counts differ by at least 1/R
in s and by less than 1/(2 R) in the path term, so more successes always score higher, by more
than 1/(2 R) (a margin no float rounding closes); with equal successes the smaller r wins.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from troop.core.judge import Verdict, mean_or_nan


@dataclass(frozen=True)
class Score:
    success: float  # s: the share of successful runs over every scenario and seed
    path_ratio: float  # r: the mean over scenarios of each one's mean over its runs (a run's:
    # over its vehicles that arrived; a run or scenario without arrivals is left out; inf: none)
    runs: int  # R
    objective: float  # J = s - r / (1 + r) / (2 R), maximised


def objective(successes: int, runs: int, path_ratio: float) -> float:
    """J of `successes` out of `runs` (R >= 1) and a mean path ratio r >= 0 (inf allowed)."""
    penalty = 1.0 if math.isinf(path_ratio) else path_ratio / (1.0 + path_ratio)
    return successes / runs - penalty / (2 * runs)


def score(verdicts: Sequence[Sequence[Verdict]]) -> Score:
    """The Score of one trial from each scenario's verdicts (one per seed, the same seeds)."""
    runs = sum(len(scenario) for scenario in verdicts)
    successes = sum(v.success for scenario in verdicts for v in scenario)
    per_scenario = [mean_or_nan(np.array([v.mean_path_ratio for v in s])) for s in verdicts]
    ratio = mean_or_nan(np.array(per_scenario))
    ratio = math.inf if math.isnan(ratio) else ratio  # no vehicle arrived: the worst
    return Score(successes / runs, ratio, runs, objective(successes, runs, ratio))
