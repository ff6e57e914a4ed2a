"""troop.record.rerun: run.rrd read back with `rr.chunk.RrdReader` and checked with
`rerun rrd verify`.

The recorder is fed by `simulate` through the app's recorder lifecycle (`record_run`) beside a
recorder that keeps what the loop handed out; the recording must hold the same poses and costs,
step for step, and finish valid on Ctrl-C. (The CLI's run.rrd and the live viewer are end-to-end
tests.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from support.rrd import entities, read, read_bars, read_points, read_scalars, static_rows, verify
from support.runs import Interrupt, Run, composed, record

from troop.config.schema import ContourPlannerConfig
from troop.core.geometry import unit_vectors
from troop.core.space import contour_angles
from troop.log_contract import RECORDING_FILE, TERMS
from troop.record.rerun.recorder import RerunRecorder


def rrd(run: Run) -> Path:
    assert run.folder is not None
    return run.folder / RECORDING_FILE


# --- fixtures ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_groups(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The paper's scenario to the end (220 steps), blocks of 7 steps (K+1 = 221 = 31 x 7 + 4)."""
    config, resolved = composed("seed=3", "record.block_steps=7")
    return record(config, resolved, tmp_path_factory.mktemp("rerun"), rrd=True)


# --- the recording -------------------------------------------------------------------------


def test_the_file_verifies_and_holds_every_pose_the_loop_fed(two_groups: Run) -> None:
    path = rrd(two_groups)
    verify(path)
    steps, positions = read_points(path, "/world/vehicles", "Points2D:positions")
    fed = two_groups.kept.positions
    assert two_groups.tally.steps == 220
    assert steps.tolist() == list(range(two_groups.tally.steps + 1))
    np.testing.assert_array_equal(positions, fed.astype(np.float32))
    (store,) = rr.chunk.RrdReader(path).recordings()
    assert (store.application_id, store.recording_id) == ("troop", "test")


def test_sim_time_is_k_dt_and_trails_join_consecutive_poses(two_groups: Run) -> None:
    path = rrd(two_groups)
    chunks = rr.chunk.RrdReader(path).stream().filter(has_timeline="sim_time")
    timed: set[int] = set()
    for batch in (chunk.to_record_batch() for chunk in chunks.to_chunks()):
        steps = batch.column("step").to_numpy()
        nanos = batch.column("sim_time").cast(pa.int64()).to_numpy()
        np.testing.assert_array_equal(nanos, np.round(steps * two_groups.scenario.dt * 1e9))
        timed.update(steps.tolist())
    assert timed == set(range(two_groups.tally.steps + 1))  # every pose was checked above
    trail_steps, strips = read(path, "/world/trails", "LineStrips2D:strips")
    fed = two_groups.kept.positions.astype(np.float32)
    assert trail_steps.tolist() == list(range(1, len(fed)))  # no segment at k = 0
    for k in (1, 7, 8, len(fed) - 1):  # inside a block and across block edges
        segments = np.array(strips[k - 1].as_py(), dtype=np.float32)  # (m, 2, 2)
        np.testing.assert_array_equal(segments[:, 0], fed[k - 1])
        np.testing.assert_array_equal(segments[:, 1], fed[k])


def test_bar_charts_contours_and_chosen_terms_are_the_loops_costs(two_groups: Run) -> None:
    path, kept = rrd(two_groups), two_groups.kept.costs
    kept_arrived = two_groups.kept.arrived
    K = two_groups.tally.steps
    assert len(kept) == K
    vehicles = two_groups.header.cost_vehicles
    assert vehicles.tolist() == [0, 1, 2, 3]  # record.costs: the first 8, so all four
    cleared = checked = 0
    for i in vehicles:
        for term in TERMS:
            steps, bars = read_bars(path, f"/costs/{i}/{term}")
            assert steps.tolist() == list(range(K))  # none at the final pose
            expected = np.array([getattr(kept[k], term)[i] for k in range(K)], dtype=np.float32)
            np.testing.assert_array_equal(bars, expected)
            _, chosen = read_scalars(path, f"/chosen/{i}/{term}")
            picks = [int(kept[k].chosen[i]) for k in range(K)]
            np.testing.assert_allclose(chosen, expected[np.arange(K), picks], rtol=1e-6)
        arrived = kept_arrived[:K, i]
        drawn = check_contour(two_groups, int(i), picks, arrived)
        assert drawn == int((~arrived).sum()) > 0  # every step before its arrival was checked
        checked += drawn
        cleared += int(arrived.sum())
    assert cleared > 0  # vehicles 1 to 3 arrive before the end: their contours are cleared
    assert checked + cleared == K * len(vehicles)  # every (vehicle, step) was looked at


def check_contour(run: Run, i: int, picks: list[int], arrived: np.ndarray) -> int:
    """Vehicle i's N contour points and the arrow to the chosen one, none once it has arrived.
    Returns the number of steps whose contour was drawn and checked."""
    planner = run.config.planner
    assert isinstance(planner, ContourPlannerConfig)
    n, r = planner.n_directions, planner.contour_radius
    ring = r * unit_vectors(contour_angles(n))
    path = rrd(run)
    steps, rows = read(path, f"/world/contour/{i}", "Points2D:positions")
    _, arrows = read(path, f"/world/contour/{i}/chosen", "Arrows2D:vectors")
    assert len(arrived) > 0
    assert steps.tolist() == list(range(len(arrived)))
    assert len(rows) == len(arrows) == len(arrived)
    drawn = 0
    for k, (row, arrow) in enumerate(zip(rows, arrows, strict=True)):
        if arrived[k]:
            assert len(row) == 0 and len(arrow) == 0
            continue
        points = np.array(row.as_py(), dtype=np.float32)
        assert points.shape == (n, 2)
        np.testing.assert_allclose(points, run.kept.positions[k, i] + ring, atol=1e-5)
        (vector,) = arrow.as_py()
        np.testing.assert_allclose(vector, ring[picks[k]], atol=1e-5)
        drawn += 1
    return drawn


def test_arrivals_and_the_status_of_a_finished_run(two_groups: Run) -> None:
    path = rrd(two_groups)
    steps, texts = read(path, "/events/arrivals", "TextLog:text")
    arrival = two_groups.tally.arrival_step
    assert np.all(arrival > 0) and len(steps) == len(arrival) == 4  # one line per vehicle
    assert sorted(steps.tolist()) == sorted(arrival.tolist())
    for k, text in zip(steps, texts, strict=True):
        vehicle = int(text.as_py()[0].split("vehicle ")[1].split()[0])
        assert arrival[vehicle] == k
    (*_, status) = static_rows(path, "/__properties/status")
    assert status["status"] == ["complete"] and status["reason"] == ["all arrived"]
    assert status["steps"] == [two_groups.tally.steps]
    (*_, document) = static_rows(path, "/run/status")
    assert "**complete** after 220 steps (all arrived)" in document["TextDocument:text"][0]


def test_only_the_selected_vehicles_have_costs(tmp_path: Path) -> None:
    config, resolved = composed(
        "scenario.max_steps=12", "record.costs.vehicles=listed", "record.costs.listed=[3,1]"
    )
    run = record(config, resolved, tmp_path, rrd=True)
    assert run.header.cost_vehicles.tolist() == [1, 3]
    recorded = {path.split("/")[2] for path in entities(rrd(run)) if path.startswith("/costs/")}
    assert recorded == {"1", "3"}
    assert not any(path.startswith("/world/contour/0") for path in entities(rrd(run)))
    assert any(path.startswith("/world/contour/1") for path in entities(rrd(run)))
    _, positions = read_points(rrd(run), "/world/vehicles", "Points2D:positions")
    assert positions.shape == (13, 4, 2)  # poses for everyone


def test_ctrl_c_leaves_a_valid_file_marked_incomplete(tmp_path: Path) -> None:
    config, resolved = composed("seed=3", "record.block_steps=10")
    with pytest.raises(KeyboardInterrupt):
        record(config, resolved, tmp_path, rrd=True, also=[Interrupt(at=25)])
    path = tmp_path / RECORDING_FILE
    verify(path)
    steps, _ = read_points(path, "/world/vehicles", "Points2D:positions")
    assert steps.tolist() == list(range(26))  # pose 25 was recorded before the interrupt
    (*_, status) = static_rows(path, "/__properties/status")
    assert status["status"] == ["incomplete"] and status["reason"] == ["KeyboardInterrupt"]
    (*_, document) = static_rows(path, "/run/status")
    assert "**incomplete** after 25 steps (KeyboardInterrupt)" in document["TextDocument:text"][0]


def test_a_recorder_needs_a_file_or_a_viewer() -> None:
    config, resolved = composed("scenario.max_steps=3")
    with pytest.raises(ValueError, match="needs a path or a live viewer"):
        record(config, resolved, also=[RerunRecorder(config.record, None)])
