"""What the figures stage writes for a run (`python -m pipelines.figures RUN`)."""

from __future__ import annotations


def expected_names(goals: int) -> set[str]:
    """The paper's figures of a run with `goals` goals (a 3-D run adds altitude.png)."""
    return {
        "fig2_start.png",
        "fig3_obstacles.png",
        *(f"fig4_goal_{g}.png" for g in range(goals)),
        "fig6_online.png",
        "fig7_goal_vectors.png",
        "fig8_composite.png",
        "fig9_paths.png",
    }
