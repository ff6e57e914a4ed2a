"""A hand-made aggregate table (runs.parquet) for the sweep-figure tests."""

from __future__ import annotations

import pandas as pd


def sweep_table() -> pd.DataFrame:
    """Two values of planner.n_directions, 5 seeds each, and a failed run that must not count
    (its value 999 appears nowhere else)."""
    rows = [
        {
            "run": f"sweep/{n}/{seed}",
            "status": "complete",
            "reason": "all arrived",
            "seed": seed,
            "planner.n_directions": n,
            "success": seed < (2 if n == 8 else 5),
            "makespan": float(100 + 10 * seed + n),
        }
        for n in (8, 72)
        for seed in range(5)
    ]
    rows.append(
        {
            "run": "sweep/999/0",
            "status": "failed",
            "reason": "ValueError: boom",
            "seed": 0,
            "planner.n_directions": 999,
            "success": None,
            "makespan": None,
        }
    )
    return pd.DataFrame(rows)
