"""The pipelines on the log of a planner without a contour (`planner=khatib`): read gives each
term's (K, c, 3) entries, the metrics are computed, and the figures skip the contour's."""

from __future__ import annotations

import numpy as np
import pytest
from support.runs import Run, composed, record

from pipelines.metrics import metrics
from pipelines.paper_figures import fig3_obstacles, figure_makers, skipped_figures
from pipelines.read import RunLog, decision_width, read_run
from troop.log_contract import TERMS


@pytest.fixture(scope="module")
def khatib(tmp_path_factory: pytest.TempPathFactory) -> tuple[Run, RunLog]:
    config, resolved = composed("planner=khatib", "seed=3", "scenario.max_steps=40")
    run = record(config, resolved, tmp_path_factory.mktemp("khatib"), mcap=True)
    assert run.folder is not None
    return run, read_run(run.folder)


def test_read_gives_the_entries_of_every_term(khatib: tuple[Run, RunLog]) -> None:
    run, log = khatib
    assert log.world["decision"] == {"kind": "potential", "entries": ["U", "dU/dx", "dU/dy"]}
    assert decision_width(log.world) == 3
    kept = run.kept.costs
    for term in TERMS:
        assert log.costs[term].shape == (40, 4, 3)
        expected = np.array([getattr(c, term) for c in kept], dtype=np.float32)
        np.testing.assert_array_equal(log.costs[term], expected)
    assert (log.chosen == 0).all()


def test_the_metrics_of_the_log(khatib: tuple[Run, RunLog]) -> None:
    run, _ = khatib
    assert run.folder is not None
    summary = metrics(run.folder)
    assert (summary["steps"], summary["n_vehicles"], summary["arrived"]) == (40, 4, 0)
    assert summary["contacts"] == summary["steps_in_core"] == 0


def test_the_figures_skip_the_contours_and_name_the_obstacle_potential(
    khatib: tuple[Run, RunLog],
) -> None:
    _, log = khatib
    names = [name for name, _ in figure_makers(log)]
    assert names == ["fig2_start", "fig3_obstacles", "fig6_online", "fig9_paths"]
    assert skipped_figures(log) == (
        "fig4, fig7 and fig8 skipped: they show a contour planner's goal function and cost "
        "vectors; this run's planner logs decisions of kind 'potential'"
    )
    title = fig3_obstacles(log).axes[0].get_title()
    assert title == "Fig. 3: obstacle potential (FIRAS sum, capped at U(rho = 0.25 rho_0))"
