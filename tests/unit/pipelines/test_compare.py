"""The comparison stage: its table on hand-written runs (every number worked out by hand), the
grouping by scenario and swept choice, failed runs counted, the markdown, and the runs' choices
read from the folders Hydra writes."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from support.hand_log import NO_OBSTACLES, hand_scenario, write_log

from pipelines.aggregate import choices
from pipelines.compare import compare, comparison_keys, comparisons, main
from pipelines.compare_report import markdown

NAN = math.nan
METRICS = (
    "success",
    "all_arrived",
    "mean_path_ratio",
    "makespan",
    "min_separation",
    "contacts",
    "steps_in_core",
    "stuck",
    "planner_ms_per_step",
)


def run(planner: str, scenario: str, status: str, *values: Any) -> dict[str, Any]:
    """A runs-table row: a run with metrics (`values` in the order of METRICS) or, without
    values, a failed job (no metrics, so its scenario comes from its scenario choice)."""
    row = {"run": f"/nowhere/{planner}/{status}", "status": status, "reason": "r"}
    row.update({"choices.planner": planner, "choices.scenario": scenario, "seed": 0})
    if not values:
        return {**row, "metrics_version": None, "scenario": None}
    return {
        **row,
        "metrics_version": 2,
        "scenario": scenario,
        **dict(zip(METRICS, values, strict=True)),
    }


T, F = True, False
RUNS = pd.DataFrame(
    [
        # success, all arrived, path ratio, makespan, min sep., contacts, core, stuck, ms
        run("paper", "two_groups", "complete", T, T, 1.0, 100, 0.8, 0, 0, 0, 1.0),
        run("paper", "two_groups", "complete", T, T, 1.2, 110, 0.9, 0, 0, 0, 2.0),
        run("paper", "two_groups", "complete", T, T, 1.4, 120, 1.0, 0, 0, 0, 3.0),
        run("paper", "two_groups", "complete", F, T, 1.2, 130, 0.7, 2, 0, 0, 2.0),
        run("paper", "two_groups", "incomplete", T, T, 9.0, 900, 9.0, 9, 9, 9, 9.0),
        run("paper", "two_groups", "failed"),
        run("passino", "two_groups", "complete", F, T, 1.5, 200, 0.5, 0, 3, 0, 0.5),
        run("passino", "two_groups", "complete", F, F, None, None, 0.6, 0, 0, 1, 0.5),
        run("passino", "two_groups", "complete", F, F, None, None, 0.4, 0, 1, 2, 0.5),
        run("paper", "open_field", "complete", T, T, 1.1, 50, 2.0, 0, 0, 0, 1.5),
    ]
)

# Wilson 95%, z = 1.959964, z^2 = 3.841459: centre = (p + z^2/2n) / d, half = z sqrt(p(1 - p)/n
# + z^2/4n^2) / d, d = 1 + z^2/n.
# 3 of 4: d = 1.960365, centre = (0.75 + 0.480182) / d = 0.627527,
#   half = 1.959964 sqrt(0.046875 + 0.060023) / d = 1.959964 * 0.326953 / d = 0.326885
# 4 of 4: centre = 1.480182 / 1.960365 = 0.755054, half = (z^2/8) / d = 0.244946: high 1
# 0 of 3: d = 2.280486, centre = half = (z^2/6) / d = 0.640243 / d = 0.280748
# 1 of 3: centre = (1/3 + 0.640243) / d = 0.426916, half = z sqrt(2/27 + z^2/36) / d
#   = 1.959964 sqrt(0.074074 + 0.106707) / d = 1.959964 * 0.425183 / d = 0.365424
# 1 of 1: d = 4.841459, centre = (1 + 1.920729) / d = 0.603275, half = (z^2/2) / d = 0.396725
# t 95%: half = t_{0.975, n-1} s / sqrt(n), t_{0.975, 3} = 3.182446, t_{0.975, 2} = 4.302653.
PAPER = {
    "planner": "paper",
    "runs": 6,
    "complete": 4,
    "incomplete": 1,  # counted, but none of its (outlandish) metrics is
    "failed": 1,
    "success_count": 3,
    "success_rate": 0.75,
    "success_ci_low": 0.300642,  # 0.627527 -/+ 0.326885
    "success_ci_high": 0.954413,
    "all_arrived_count": 4,
    "all_arrived_rate": 1.0,
    "all_arrived_ci_low": 0.510109,  # 0.755054 - 0.244946
    "all_arrived_ci_high": 1.0,
    "mean_path_ratio_n": 4,
    "mean_path_ratio_mean": 1.2,
    "mean_path_ratio_std": 0.163299,  # sqrt(0.08 / 3)
    "mean_path_ratio_ci_low": 0.940154,  # 1.2 -/+ 3.182446 * 0.163299 / 2 = 0.259846
    "mean_path_ratio_ci_high": 1.459846,
    "makespan_n": 4,
    "makespan_mean": 115.0,
    "makespan_std": 12.909944,  # sqrt(500 / 3)
    "makespan_ci_low": 94.457397,  # 115 -/+ 3.182446 * 12.909944 / 2 = 20.542603
    "makespan_ci_high": 135.542603,
    "min_separation_n": 4,
    "min_separation_mean": 0.85,
    "min_separation_std": 0.129099,  # sqrt(0.05 / 3)
    "min_separation_ci_low": 0.644574,  # 0.85 -/+ 3.182446 * 0.129099 / 2 = 0.205426
    "min_separation_ci_high": 1.055426,
    "min_separation_min": 0.7,
    "contacts_n": 4,
    "contacts_mean": 0.5,
    "contacts_std": 1.0,  # sqrt(3 / 3)
    "contacts_ci_low": -1.091223,  # 0.5 -/+ 3.182446 / 2
    "contacts_ci_high": 2.091223,
    "contacts_runs": 1,
    "steps_in_core_n": 4,
    "steps_in_core_mean": 0.0,
    "steps_in_core_std": 0.0,
    "steps_in_core_ci_low": 0.0,
    "steps_in_core_ci_high": 0.0,
    "steps_in_core_runs": 0,
    "stuck_n": 4,
    "stuck_mean": 0.0,
    "stuck_std": 0.0,
    "stuck_ci_low": 0.0,
    "stuck_ci_high": 0.0,
    "stuck_runs": 0,
    "planner_ms_per_step_n": 4,
    "planner_ms_per_step_mean": 2.0,
    "planner_ms_per_step_std": 0.816497,  # sqrt(2 / 3)
    "planner_ms_per_step_ci_low": 0.700772,  # 2 -/+ 3.182446 * 0.816497 / 2 = 1.299228
    "planner_ms_per_step_ci_high": 3.299228,
}
PASSINO = {
    "planner": "passino",
    "runs": 3,
    "complete": 3,
    "incomplete": 0,
    "failed": 0,
    "success_count": 0,
    "success_rate": 0.0,
    "success_ci_low": 0.0,  # 0.280748 -/+ 0.280748
    "success_ci_high": 0.561497,
    "all_arrived_count": 1,
    "all_arrived_rate": 1 / 3,
    "all_arrived_ci_low": 0.061492,  # 0.426916 -/+ 0.365424
    "all_arrived_ci_high": 0.792340,
    "mean_path_ratio_n": 1,  # the runs with an arrived vehicle
    "mean_path_ratio_mean": 1.5,
    "mean_path_ratio_std": NAN,  # one value: no interval
    "mean_path_ratio_ci_low": NAN,
    "mean_path_ratio_ci_high": NAN,
    "makespan_n": 1,  # the runs in which all arrived
    "makespan_mean": 200.0,
    "makespan_std": NAN,
    "makespan_ci_low": NAN,
    "makespan_ci_high": NAN,
    "min_separation_n": 3,
    "min_separation_mean": 0.5,
    "min_separation_std": 0.1,
    "min_separation_ci_low": 0.251586,  # 0.5 -/+ 4.302653 * 0.1 / sqrt(3) = 0.248414
    "min_separation_ci_high": 0.748414,
    "min_separation_min": 0.4,
    "contacts_n": 3,
    "contacts_mean": 0.0,
    "contacts_std": 0.0,
    "contacts_ci_low": 0.0,
    "contacts_ci_high": 0.0,
    "contacts_runs": 0,
    "steps_in_core_n": 3,
    "steps_in_core_mean": 4 / 3,
    "steps_in_core_std": 1.527525,  # sqrt((25/9 + 16/9 + 1/9) / 2)
    "steps_in_core_ci_low": -2.461250,  # 4/3 -/+ 4.302653 * 1.527525 / sqrt(3) = 3.794583
    "steps_in_core_ci_high": 5.127916,
    "steps_in_core_runs": 2,
    "stuck_n": 3,
    "stuck_mean": 1.0,
    "stuck_std": 1.0,
    "stuck_ci_low": -1.484138,  # 1 -/+ 4.302653 / sqrt(3)
    "stuck_ci_high": 3.484138,
    "stuck_runs": 2,
    "planner_ms_per_step_n": 3,
    "planner_ms_per_step_mean": 0.5,
    "planner_ms_per_step_std": 0.0,
    "planner_ms_per_step_ci_low": 0.5,
    "planner_ms_per_step_ci_high": 0.5,
}


def assert_row(row: pd.Series, expected: dict[str, Any]) -> None:
    assert list(row.index) == list(expected)
    for name, value in expected.items():
        if isinstance(value, str):
            assert row[name] == value, name
        else:
            assert row[name] == pytest.approx(value, abs=1e-6, nan_ok=True), name


def test_the_table_of_hand_written_runs_is_exact() -> None:
    keys, tables = comparisons(RUNS, ["planner", "scenario", "seed"])
    assert keys == ["planner"]
    assert list(tables) == ["open_field", "two_groups"]  # the failed run is a two_groups run
    two_groups = tables["two_groups"]
    assert two_groups["planner"].tolist() == ["paper", "passino"]
    assert_row(two_groups.iloc[0], PAPER)
    assert_row(two_groups.iloc[1], PASSINO)
    field = tables["open_field"].iloc[0]
    assert (field["planner"], field["runs"], field["complete"]) == ("paper", 1, 1)
    # 1 of 1: 0.603275 -/+ 0.396725
    assert (field["success_ci_low"], field["success_ci_high"]) == pytest.approx(
        (0.206549, 1.0), abs=1e-6
    )
    assert math.isnan(field["makespan_ci_low"])


def test_the_markdown_reads_as_a_papers_table() -> None:
    table = comparisons(RUNS, ["seed"])[1]["two_groups"]
    text = markdown(table, ["planner"], "two_groups", "sweep")
    lines = text.splitlines()
    assert lines[0] == "## two_groups"
    assert lines[2] == "9 runs (7 complete, 1 incomplete, 1 failed) from sweep."
    assert lines[4] == (
        "| planner | runs | complete | incomplete | failed | success | all arrived | path ratio "
        "| makespan | min separation | contacts | core entries | stuck | planner ms/step |"
    )
    assert lines[5] == "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    assert lines[6] == (
        "| paper | 6 | 4 | 1 | 1 | 75% [30, 95] | 100% [51, 100] | 1.20 | 115 | 0.85 (0.70) "
        "| 0.50 (1) | 0.00 (0) | 0.00 (0) | 2.00 |"
    )
    assert lines[7] == (
        "| passino | 3 | 3 | 0 | 0 | 0% [0, 56] | 33% [6, 79] | 1.50 | 200 | 0.50 (0.40) "
        "| 0.00 (0) | 1.33 (2) | 1.00 (2) | 0.50 |"
    )
    legend = [line for line in lines if line.startswith("- **")]
    assert len(legend) == 10 and legend[1].startswith("- **success**: the share of complete")


def test_a_row_without_complete_runs_says_so() -> None:
    failed = pd.DataFrame(
        [run("orca", "two_groups", "failed"), run("orca", "two_groups", "failed")]
    )
    table = comparisons(failed, [])[1]["two_groups"]
    assert table[["runs", "complete", "failed"]].iloc[0].tolist() == [2, 0, 2]
    row = markdown(table, ["planner"], "two_groups", "s").splitlines()[6]
    assert row == "| orca | 2 | 0 | 0 | 2 | — | — | — | — | — | — | — | — | — |"


def test_the_keys_are_the_planner_and_the_other_choices_that_vary() -> None:
    runs = pd.DataFrame(
        {
            "choices.planner": ["paper", "paper", "passino", "passino"],
            "choices.scenario": ["two_groups", "open_field"] * 2,
            "choices.sensing": ["full", "local"] * 2,
            "choices.record": ["default"] * 4,
            "planner": ["paper", "paper", "passino", "passino"],  # the group's override
            "planner.w_neighbour": [1.0, 2.0, None, None],
            "scenario.max_steps": [40] * 4,
            "seed": [0, 1, 2, 3],
        }
    )
    swept = ["planner", "planner.w_neighbour", "scenario.max_steps", "seed"]
    keys = comparison_keys(runs, swept)
    assert keys == ["choices.planner", "choices.sensing", "planner.w_neighbour"]
    just_one = runs.assign(**{"choices.planner": "paper"})[["choices.planner", "seed"]]
    assert comparison_keys(just_one, ["seed"]) == ["choices.planner"]  # always the planner


def hydra_files(folder: Path, planner: str, overrides: str = "", config: str = "") -> None:
    """What Hydra writes for a job: its overrides (`planner=...`, `seed=0` and `overrides`), its
    choices, and its composed config (`config`, YAML)."""
    hydra = folder / ".hydra"
    hydra.mkdir(parents=True, exist_ok=True)
    (hydra / "overrides.yaml").write_text(f"- planner={planner}\n- seed=0\n{overrides}")
    (hydra / "hydra.yaml").write_text(
        "hydra:\n  runtime:\n    choices:\n"
        f"      planner: {planner}\n      scenario: hand\n      hydra/launcher: basic\n"
    )
    (hydra / "config.yaml").write_text(config)


def test_compare_of_run_folders_counts_the_failed_job_under_its_choice(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]]), NO_OBSTACLES)
    poses = np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[2.0, 0.0]]])  # arrives at k = 2
    write_log(sweep / "a", scenario, poses)  # its logged config: w_neighbour 1
    hydra_files(sweep / "a", "paper", overrides="- planner.w_neighbour=1\n")
    failed = sweep / "b"  # w_neighbour not overridden: the composed config's, as is its scenario
    hydra_files(failed, "passino", config="scenario: {name: hand}\nplanner: {w_neighbour: 2.0}\n")
    (failed / "failed.json").write_text(json.dumps({"error": "ValueError: boom"}))
    assert choices(failed) == {"choices.planner": "passino", "choices.scenario": "hand"}
    runs, written = compare([sweep])
    assert runs["choices.planner"].tolist() == ["paper", "passino"]
    assert runs["scenario"].tolist() == ["hand", "hand"]
    assert runs["planner.w_neighbour"].tolist() == [1.0, 2.0]
    assert written == {"hand": sweep / "compare" / "hand.md"}
    table = pd.read_csv(sweep / "compare" / "hand.csv")
    assert table[["planner", "planner.w_neighbour"]].to_numpy().tolist() == [
        ["paper", 1.0],
        ["passino", 2.0],
    ]
    assert table[["runs", "complete", "failed"]].to_numpy().tolist() == [[1, 1, 0], [1, 0, 1]]
    assert table.loc[0, "makespan_mean"] == 2
    pd.testing.assert_frame_equal(pd.read_parquet(sweep / "compare" / "hand.parquet"), table)
    assert (sweep / "compare" / "hand.png").stat().st_size > 10_000


def test_a_scenario_name_with_dots_keeps_them_in_every_file(tmp_path: Path) -> None:
    job = tmp_path / "sweep" / "a"
    hydra_files(job, "paper", config="scenario: {name: hand.v2}\n")
    (job / "failed.json").write_text(json.dumps({"error": "ValueError: boom"}))
    _, written = compare([tmp_path / "sweep"])
    out = tmp_path / "sweep" / "compare"
    assert written == {"hand.v2": out / "hand.v2.md"}
    assert sorted(p.name for p in out.iterdir()) == [
        f"hand.v2.{kind}" for kind in ("csv", "md", "parquet", "png")
    ]


def test_a_bad_hydra_yaml_gives_no_choices(tmp_path: Path) -> None:
    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "hydra.yaml").write_text("hydra: [unclosed")
    assert choices(tmp_path) == {}
    (tmp_path / ".hydra" / "hydra.yaml").write_text("- a list\n")
    assert choices(tmp_path) == {}


def test_nothing_to_compare_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([str(tmp_path)]) == 1
    error = capsys.readouterr().err
    assert error == f"pipelines.compare: error: {tmp_path}: no run folders (run.mcap or .hydra/)\n"
    hydra_files(tmp_path / "job", "paper")
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert main([str(tmp_path / "job"), "--out", str(blocked / "out")]) == 1
    error = capsys.readouterr().err
    assert error.startswith(f"pipelines.compare: error: {blocked / 'out'}: cannot write")
