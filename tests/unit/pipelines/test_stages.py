"""Pipeline stages on logs written by the project's own MCAP writer: read, metrics, aggregate,
and the intervals they report. (The stage commands themselves are end-to-end tests.)"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from support.hand_log import CONFIG, NO_OBSTACLES, N, foreign_mcap, hand_scenario, write_log
from support.mcap_log import read_log

from pipelines.aggregate import main as aggregate_main
from pipelines.metrics import StuckRule, metrics
from pipelines.read import LogError, read_run
from pipelines.stats import mean_interval, t_half_width, wilson
from troop.core.world import Obstacles


@pytest.fixture()
def known_run(tmp_path: Path) -> Path:
    """Vehicle 0 walks 3 unit steps along x to its goal at (3, 0) and holds; vehicle 1 sits at
    (1, 0.4) and then (1, 1), its goal far away; one obstacle of width 2 at (3, 2)."""
    obstacles = Obstacles(np.array([[3.0, 2.0]]), np.array([1.0]), np.array([2.0]))
    scenario = hand_scenario(
        np.array([[0.0, 0.0], [1.0, 0.4]]), np.array([[3.0, 0.0], [9.0, 9.0]]), obstacles
    )
    poses = np.array(
        [
            [[0.0, 0.0], [1.0, 0.4]],
            [[1.0, 0.0], [1.0, 0.4]],  # separation 0.4: a contact, below the safe distance
            [[2.0, 0.0], [1.0, 1.0]],
            [[3.0, 0.0], [1.0, 1.0]],  # arrived; 2 from the obstacle centre = 1 width
            [[3.0, 0.0], [1.0, 1.0]],
        ]
    )
    return write_log(tmp_path / "known", scenario, poses)


# --- metrics -----------------------------------------------------------------------------------


def test_metrics_of_known_positions(known_run: Path) -> None:
    summary = metrics(known_run, StuckRule(window=3, progress=0.5))
    vehicles = pd.read_parquet(known_run / "vehicles.parquet")
    v0, v1 = vehicles.iloc[0], vehicles.iloc[1]
    assert v0["arrived"] and v0["steps_to_arrive"] == 3
    assert v0["path_length"] == pytest.approx(3.0)
    assert v0["path_ratio"] == pytest.approx(3.0 / 2.5)  # 3 - tolerance 0.5
    assert v0["min_separation"] == pytest.approx(0.4)
    assert v0["contacts"] == 1  # pose 1 only: 0.4 < 2 * 0.25
    # separations: |(1, 0.4)| = 1.08, 0.4, |(1, 1)| = 1.41, |(2, 1)| = 2.24, 2.24
    assert v0["steps_below_safe"] == 1
    assert v0["min_clearance"] == pytest.approx(1.0)  # (3, 0) is 2 from (3, 2), width 2
    assert v0["steps_in_core"] == 0  # the core is distance < 1 width
    assert not v0["stuck"]
    assert not v1["arrived"] and math.isnan(v1["steps_to_arrive"])
    assert v1["path_length"] == pytest.approx(0.6)
    assert math.isnan(v1["path_ratio"])
    assert v1["stuck"]  # no progress at all over the last 3 steps
    assert v1["min_clearance"] == pytest.approx(math.hypot(2.0, 1.0) / 2.0)
    assert summary["contacts"] == 2  # counted once per vehicle of the pair
    assert summary["arrived"] == 1 and not summary["success"]
    assert summary["stuck"] == 1
    assert json.loads((known_run / "metrics.json").read_text())["steps"] == 4
    assert len(pd.read_csv(known_run / "vehicles.csv")) == 2


def test_a_vehicle_entering_a_core_is_counted(tmp_path: Path) -> None:
    obstacles = Obstacles(np.array([[0.0, 0.0]]), np.array([4.0]), np.array([2.0]))
    scenario = hand_scenario(np.array([[-5.0, 0.5]]), np.array([[5.0, 0.5]]), obstacles)
    xs = np.arange(-5.0, 5.5, 1.0)
    poses = np.stack([xs, np.full_like(xs, 0.5)], axis=1)[:, None, :]
    metrics(write_log(tmp_path / "core", scenario, poses))
    vehicle = pd.read_parquet(tmp_path / "core" / "vehicles.parquet").iloc[0]
    # inside the core (distance < 2) at x = -1, 0, 1: |(x, 0.5)| = 1.12, 0.5, 1.12
    assert vehicle["steps_in_core"] == 3
    assert vehicle["min_clearance"] == pytest.approx(0.25)
    assert vehicle["arrived"]


def test_mean_heading_change_wraps_angles(tmp_path: Path) -> None:
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[9.0, 9.0]]), NO_OBSTACLES)
    poses = np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[2.0, 0.0]]])
    # a turn of 2 pi - 6 = 0.283 across the +-pi seam, then none
    headings = np.array([[3.0], [-3.0], [-3.0]])
    folder = write_log(tmp_path / "turns", scenario, poses, headings=headings, map_cells=4)
    metrics(folder)
    change = pd.read_parquet(folder / "vehicles.parquet")["mean_heading_change"].iloc[0]
    assert change == pytest.approx((2 * math.pi - 6.0) / 2)


# --- read ----------------------------------------------------------------------------------


def test_read_matches_an_independent_decode(known_run: Path) -> None:
    log = read_run(known_run)
    decoded = read_log(known_run / "run.mcap")
    assert np.array_equal(log.positions, decoded.positions())
    assert np.allclose(log.headings, decoded.headings())
    assert log.complete and log.steps == 4
    assert len(decoded.costs) == 4
    for k, message in enumerate(decoded.costs):
        assert len(message.decoded.vehicles) == 2
        for c, vehicle in enumerate(message.decoded.vehicles):
            assert np.array_equal(
                log.costs["composite"][k, c], np.array(vehicle.composite, np.float32)
            )
            assert log.chosen[k, c] == vehicle.chosen
    for term in ("goal", "obstacle", "neighbour", "composite"):
        assert np.array_equal(log.costs[term], decoded.term(term))
    assert log.costs["composite"].shape == (4, 2, N)
    assert log.cost_vehicles.tolist() == [0, 1]
    assert log.obstacle_map.shape == (8, 8)
    assert log.world == decoded.world and log.config == decoded.config == CONFIG


def test_an_incomplete_run_reads_and_is_flagged(tmp_path: Path) -> None:
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[9.0, 0.0]]), NO_OBSTACLES)
    poses = np.array([[[0.0, 0.0]], [[1.0, 0.0]]])
    log = read_run(write_log(tmp_path / "cut", scenario, poses, complete=False))
    assert not log.complete and log.reason == "Boom"


@pytest.mark.parametrize("kind", ["missing", "truncated", "foreign", "not mcap", "corrupt"])
def test_bad_logs_raise_a_clear_error(kind: str, known_run: Path, tmp_path: Path) -> None:
    path = tmp_path / "bad.mcap"
    if kind == "truncated":
        path.write_bytes((known_run / "run.mcap").read_bytes()[:3000])
    elif kind == "corrupt":  # garbage in the middle, both ends intact
        data = bytearray((known_run / "run.mcap").read_bytes())
        data[200:-200] = bytes(b ^ 0x5A for b in data[200:-200])
        path.write_bytes(bytes(data))
    elif kind == "foreign":
        foreign_mcap(path)
    elif kind == "not mcap":
        path.write_text("hello")
    with pytest.raises(LogError, match=str(path)) as error:
        read_run(path)
    expected = {
        "missing": "no such file",
        "truncated": "truncated",
        "foreign": "not a troop run",
        "corrupt": "corrupt",
    }
    assert expected.get(kind, "not an MCAP file") in str(error.value)


# --- aggregate ---------------------------------------------------------------------------------


def test_aggregate_a_mixed_folder(
    known_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = tmp_path / "sweep"
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[3.0, 0.0]]), NO_OBSTACLES)
    walk = np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[2.0, 0.0]], [[3.0, 0.0]]])
    for job, n in enumerate((16, 16, 32, 32)):
        config = {**CONFIG, "planner": {**CONFIG["planner"], "n_directions": n}, "seed": job}
        write_log(
            sweep / str(job),
            scenario,
            walk[: 4 - job % 2],  # job 1 stops one step short of its goal
            complete=job != 3,
            overrides=[f"seed={job}", f"planner.n_directions={n}"],
            config=config,
        )
    (sweep / "4").mkdir()
    (sweep / "4" / "run.mcap").write_bytes((known_run / "run.mcap").read_bytes()[:2000])
    (sweep / "5").mkdir()
    foreign_mcap(sweep / "5" / "run.mcap")
    assert aggregate_main([str(sweep)]) == 0
    stdout = capsys.readouterr().out
    runs = pd.read_parquet(sweep / "runs.parquet")
    status = dict(zip(runs["run"].map(lambda r: Path(r).name), runs["status"], strict=True))
    assert status == {
        "0": "complete",
        "1": "complete",
        "2": "complete",
        "3": "incomplete",
        "4": "failed",
        "5": "failed",
    }
    reasons = dict(zip(runs["run"].map(lambda r: Path(r).name), runs["reason"], strict=True))
    assert "truncated" in reasons["4"] and "not a troop run" in reasons["5"]
    assert "failed" in stdout and "incomplete" in stdout
    assert stdout.startswith("6 runs: 3 complete, 3 settings\n")
    assert (
        runs.set_index(runs["run"].map(lambda r: Path(r).name)).loc["2", "planner.n_directions"]
        == 32
    )
    summary = pd.read_csv(sweep / "summary.csv")
    assert summary["planner.n_directions"].tolist()[:2] == [16, 32]
    unknown = summary.iloc[2]  # the broken runs have no overrides: a group of their own
    assert math.isnan(unknown["planner.n_directions"]) and unknown["failed"] == 2
    by16 = summary.iloc[0]
    assert (by16["runs"], by16["complete"]) == (2, 2)
    assert by16["all_arrived_rate"] == 0.5  # job 1 stopped one step short of its goal
    low, high = wilson(1, 2)
    assert (by16["all_arrived_ci_low"], by16["all_arrived_ci_high"]) == pytest.approx(
        (float(low), float(high))
    )
    by32 = summary.iloc[1]
    assert (by32["runs"], by32["complete"], by32["incomplete"]) == (2, 1, 1)
    assert (sweep / "summary.parquet").exists() and (sweep / "runs.csv").exists()


def test_aggregate_of_nothing_is_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert aggregate_main([str(tmp_path)]) == 1
    error = capsys.readouterr().err
    assert error.startswith("pipelines.aggregate: error: ") and "no run folders" in error
    assert list(tmp_path.iterdir()) == []


# --- the intervals -----------------------------------------------------------------------------


def test_wilson_interval_matches_hand_values() -> None:
    low, high = wilson(95, 100)
    assert low == pytest.approx(0.8882, abs=1e-4) and high == pytest.approx(0.9785, abs=1e-4)
    assert wilson(0, 10)[0] == pytest.approx(0.0, abs=1e-12)


def test_wilson_is_vectorised_and_nan_without_runs() -> None:
    low, high = wilson(np.array([0.0, 95.0, 3.0]), np.array([10.0, 100.0, 0.0]))
    assert low[:2].tolist() == pytest.approx([0.0, 0.8882], abs=1e-4)
    assert high[:2].tolist() == pytest.approx([0.2775, 0.9785], abs=1e-4)
    assert math.isnan(low[2]) and math.isnan(high[2])


def test_t_interval_matches_hand_values() -> None:
    # t_{0.975, 4} = 2.776445: 5 values of standard deviation 1
    assert float(t_half_width(1.0, 5)) == pytest.approx(2.776445 / math.sqrt(5), rel=1e-6)
    assert math.isnan(float(t_half_width(1.0, 1)))
    mean, std, low, high = mean_interval(np.array([1.0, 2.0, 3.0]))
    assert (mean, std) == pytest.approx((2.0, 1.0))
    assert (low, high) == pytest.approx((2.0 - 4.302653 / math.sqrt(3), 2.0 + 4.302653 / 3**0.5))
    assert mean_interval(np.array([4.0]))[0] == 4.0
    assert all(math.isnan(v) for v in mean_interval(np.array([4.0]))[1:])
    assert all(math.isnan(v) for v in mean_interval(np.array([])))
