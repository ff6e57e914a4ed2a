"""run.rrd: the Rerun recording, read back with `rr.chunk.RrdReader` and opened in the real viewer.

The recorder is fed by `simulate` beside a recorder that keeps what the loop handed out; the
recording must hold the same poses and costs, step for step, and finish valid on Ctrl-C. The
viewer test opens the file in a headless viewer (software Vulkan: mesa-vulkan-drivers) and
requires every view of the default blueprint to draw without a report.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from troop.planner import CostTerms, contour_angles, unit_vectors
from troop.record.rerun_log import RerunRecorder, viewer_executable
from troop.recorder import Recorders, RunOutcome, StepRecord, TrajectoryRecorder, cost_vehicles
from troop.scenario import build_scenario
from troop.seeding import stream
from troop.simulation import RunSummary, Scenario, simulate

from troop.config import Config, Viewer

RERUN = viewer_executable() or "rerun"


class CostKeeper:
    """Keeps the costs and arrival flags the loop hands out, by step."""

    def __init__(self) -> None:
        self.costs: dict[int, CostTerms] = {}
        self.arrived: dict[int, np.ndarray] = {}

    def record(self, step: StepRecord) -> None:
        self.arrived[step.step] = step.arrived.copy()
        if step.costs is not None:
            self.costs[step.step] = step.costs

    def close(self, outcome: RunOutcome) -> None:
        pass


class Interrupt:
    """Raises KeyboardInterrupt when handed step `at`, as Ctrl-C would inside the loop."""

    def __init__(self, at: int) -> None:
        self.at = at

    def record(self, step: StepRecord) -> None:
        if step.step == self.at:
            raise KeyboardInterrupt

    def close(self, outcome: RunOutcome) -> None:
        pass


class Recorded:
    """A run recorded to `path`, with what the loop handed out."""

    def __init__(
        self,
        config: Config,
        path: Path | None,
        vehicles: np.ndarray | None = None,
        recording_id: str = "test",
        after: list | None = None,
    ) -> None:
        self.config = config
        self.path = path
        self.scenario: Scenario = build_scenario(config.scenario, config.seed)
        if vehicles is None:
            vehicles = cost_vehicles(config.record.costs, self.scenario.n_vehicles)
        self.vehicles = vehicles
        self.poses = TrajectoryRecorder()
        self.kept = CostKeeper()
        recorder = RerunRecorder(
            self.scenario, config.planner, config.record, vehicles, recording_id, path
        )
        recorders = Recorders([recorder, self.poses, self.kept, *(after or [])])
        self.summary: RunSummary = simulate(
            self.scenario, config.planner, stream(config.seed, "perturbation"), recorders
        )


# --- reading run.rrd -----------------------------------------------------------------------


def read(path: Path, entity: str, component: str) -> tuple[np.ndarray, list]:
    """(steps, values per row) of one component of one entity, in step order."""
    chunks = rr.chunk.RrdReader(path).stream().filter(content=entity, has_timeline="step")
    batches = [chunk.to_record_batch() for chunk in chunks.to_chunks()]
    batches = [b for b in batches if component in b.schema.names]
    steps = np.concatenate([b.column("step").to_numpy() for b in batches])
    values = pa.concat_arrays([b.column(component) for b in batches])
    order = np.argsort(steps, kind="stable")
    return steps[order], [values[int(i)] for i in order]


def read_points(path: Path, entity: str, component: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, (rows, n, 2) float32) of a Vec2D component with n instances per row."""
    steps, rows = read(path, entity, component)
    points = np.array([row.values.flatten().to_numpy() for row in rows], dtype=np.float32)
    return steps, points.reshape(len(rows), -1, 2)


def read_scalars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    steps, rows = read(path, entity, "Scalars:scalars")
    return steps, np.array([row.values.to_numpy()[0] for row in rows])


def read_bars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, (rows, N)) bar chart values."""
    steps, rows = read(path, entity, "BarChart:values")
    bars = []
    for row in rows:
        (tensor,) = row.as_py()
        assert tensor["shape"] == [len(tensor["buffer"])]
        bars.append(tensor["buffer"])
    return steps, np.array(bars, dtype=np.float32)


def static_rows(path: Path, entity: str) -> list[dict]:
    """The static rows of `entity`, in the order they were written (the last one holds)."""
    chunks = rr.chunk.RrdReader(path).stream().filter(content=entity, is_static=True)
    return [row for chunk in chunks.to_chunks() for row in chunk.to_record_batch().to_pylist()]


def entities(path: Path) -> set[str]:
    return {chunk.entity_path for chunk in rr.chunk.RrdReader(path).stream().to_chunks()}


def verify(path: Path) -> None:
    done = subprocess.run(
        [RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr


def mcap_positions(path: Path) -> np.ndarray:
    """(K+1, m, 2) poses of run.mcap, decoded with mcap_protobuf."""
    with path.open("rb") as file:
        reader = make_reader(file, decoder_factories=[DecoderFactory()])
        poses = reader.iter_decoded_messages(topics=["/vehicles/poses"], log_time_order=True)
        return np.array([[(p.position.x, p.position.y) for p in m.poses] for *_, m in poses])


# --- fixtures ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def module_tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("rerun")


@pytest.fixture(scope="module")
def two_groups(module_tmp: Path) -> Recorded:
    """The paper's scenario to the end (220 steps), blocks of 7 steps (K+1 = 221 = 31 x 7 + 4)."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    GlobalHydra.instance().clear()
    with initialize_config_module(version_base="1.3", config_module="troop.conf"):
        cfg = compose("config", overrides=["seed=3", "record.block_steps=7"])
    GlobalHydra.instance().clear()
    return Recorded(OmegaConf.to_object(cfg), module_tmp / "two_groups.rrd")


# --- the recording -------------------------------------------------------------------------


def test_the_file_verifies_and_holds_every_pose_the_loop_fed(two_groups: Recorded) -> None:
    verify(two_groups.path)
    steps, positions = read_points(two_groups.path, "/world/vehicles", "Points2D:positions")
    fed = two_groups.poses.positions
    assert steps.tolist() == list(range(two_groups.summary.steps + 1))
    np.testing.assert_array_equal(positions, fed.astype(np.float32))
    (store,) = rr.chunk.RrdReader(two_groups.path).recordings()
    assert (store.application_id, store.recording_id) == ("troop", "test")


def test_sim_time_is_k_dt_and_trails_join_consecutive_poses(two_groups: Recorded) -> None:
    chunks = rr.chunk.RrdReader(two_groups.path).stream().filter(has_timeline="sim_time")
    for batch in (chunk.to_record_batch() for chunk in chunks.to_chunks()):
        steps = batch.column("step").to_numpy()
        nanos = batch.column("sim_time").cast(pa.int64()).to_numpy()
        np.testing.assert_array_equal(nanos, np.round(steps * two_groups.scenario.dt * 1e9))
    trail_steps, strips = read(two_groups.path, "/world/trails", "LineStrips2D:strips")
    fed = two_groups.poses.positions.astype(np.float32)
    assert trail_steps.tolist() == list(range(1, len(fed)))  # no segment at k = 0
    for k in (1, 7, 8, len(fed) - 1):  # inside a block and across block edges
        segments = np.array(strips[k - 1].as_py(), dtype=np.float32)  # (m, 2, 2)
        np.testing.assert_array_equal(segments[:, 0], fed[k - 1])
        np.testing.assert_array_equal(segments[:, 1], fed[k])


def test_bar_charts_contours_and_chosen_terms_are_the_loops_costs(two_groups: Recorded) -> None:
    path, kept = two_groups.path, two_groups.kept.costs
    kept_arrived = two_groups.kept.arrived
    K = two_groups.summary.steps
    cleared = 0
    for i in two_groups.vehicles:
        for term in ("goal", "obstacle", "neighbour", "composite"):
            steps, bars = read_bars(path, f"/costs/{i}/{term}")
            assert steps.tolist() == list(range(K))  # none at the final pose
            expected = np.array([getattr(kept[k], term)[i] for k in range(K)], dtype=np.float32)
            np.testing.assert_array_equal(bars, expected)
            _, chosen = read_scalars(path, f"/chosen/{i}/{term}")
            picks = [kept[k].chosen[i] for k in range(K)]
            np.testing.assert_allclose(chosen, expected[np.arange(K), picks], rtol=1e-6)
        arrived = np.array([kept_arrived[k][i] for k in range(K)])
        cleared += check_contour(two_groups, i, picks, arrived)
    assert cleared > 0  # vehicles 1 to 3 arrive before the end: their contours are cleared


def check_contour(run: Recorded, i: int, picks: list[int], arrived: np.ndarray) -> int:
    """Vehicle i's N contour points and the arrow to the chosen one, none once it has arrived."""
    n, r = run.config.planner.n_directions, run.config.planner.contour_radius
    ring = r * unit_vectors(contour_angles(n))
    steps, rows = read(run.path, f"/world/contour/{i}", "Points2D:positions")
    _, arrows = read(run.path, f"/world/contour/{i}/chosen", "Arrows2D:vectors")
    assert steps.tolist() == list(range(len(arrived)))
    for k, (row, arrow) in enumerate(zip(rows, arrows, strict=True)):
        if arrived[k]:
            assert len(row) == 0 and len(arrow) == 0
            continue
        points = np.array(row.as_py(), dtype=np.float32)
        np.testing.assert_allclose(points, run.poses.positions[k, i] + ring, atol=1e-5)
        (vector,) = arrow.as_py()
        np.testing.assert_allclose(vector, ring[picks[k]], atol=1e-5)
    return int(arrived.sum())


def test_arrivals_and_the_status_of_a_finished_run(two_groups: Recorded) -> None:
    steps, texts = read(two_groups.path, "/events/arrivals", "TextLog:text")
    arrival = two_groups.summary.arrival_step
    assert sorted(steps.tolist()) == sorted(arrival.tolist())
    for k, text in zip(steps, texts, strict=True):
        vehicle = int(text.as_py()[0].split("vehicle ")[1].split()[0])
        assert arrival[vehicle] == k
    (*_, status) = static_rows(two_groups.path, "/__properties/status")
    assert status["status"] == ["complete"] and status["reason"] == ["all arrived"]
    assert status["steps"] == [two_groups.summary.steps]
    (*_, document) = static_rows(two_groups.path, "/run/status")
    assert "**complete** after 220 steps (all arrived)" in document["TextDocument:text"][0]


def test_only_the_selected_vehicles_have_costs(
    compose_config: Callable[..., Config], tmp_path: Path
) -> None:
    config = compose_config("scenario.max_steps=12")
    run = Recorded(config, tmp_path / "run.rrd", vehicles=np.array([1, 3]))
    recorded = {path.split("/")[2] for path in entities(run.path) if path.startswith("/costs/")}
    assert recorded == {"1", "3"}
    assert not any(path.startswith("/world/contour/0") for path in entities(run.path))
    _, positions = read_points(run.path, "/world/vehicles", "Points2D:positions")
    assert positions.shape == (13, 4, 2)  # poses for everyone


def test_ctrl_c_leaves_a_valid_file_marked_incomplete(
    compose_config: Callable[..., Config], tmp_path: Path
) -> None:
    config = compose_config("seed=3", "record.block_steps=10")
    with pytest.raises(KeyboardInterrupt):
        Recorded(config, tmp_path / "run.rrd", after=[Interrupt(at=25)])
    path = tmp_path / "run.rrd"
    verify(path)
    steps, _ = read_points(path, "/world/vehicles", "Points2D:positions")
    assert steps.tolist() == list(range(26))  # pose 25 was recorded before the interrupt
    (*_, status) = static_rows(path, "/__properties/status")
    assert status["status"] == ["incomplete"] and status["reason"] == ["KeyboardInterrupt"]
    (*_, document) = static_rows(path, "/run/status")
    assert "**incomplete** after 25 steps (KeyboardInterrupt)" in document["TextDocument:text"][0]


def test_the_cli_writes_run_rrd_with_the_poses_of_run_mcap(tmp_path: Path) -> None:
    folder = tmp_path / "run"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "troop.run",
            "seed=3",
            "scenario.max_steps=40",
            f"hydra.run.dir={folder}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    rrd = folder / "run.rrd"
    verify(rrd)
    (store,) = rr.chunk.RrdReader(rrd).recordings()
    assert store.application_id == "troop"
    assert store.recording_id.startswith("two_groups-seed3-")
    steps, positions = read_points(rrd, "/world/vehicles", "Points2D:positions")
    logged = mcap_positions(folder / "run.mcap")
    assert steps.tolist() == list(range(len(logged))) and len(logged) == 41
    np.testing.assert_array_equal(positions, logged.astype(np.float32))


# --- the viewer ----------------------------------------------------------------------------


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def settled_views(viewer: object, timeout: float = 20.0) -> list:
    """The views once loading is over and they have drawn a few frames."""
    deadline = time.monotonic() + timeout
    while True:
        state = viewer.get_state()
        if state.views and not state.loading:
            break
        assert time.monotonic() < deadline, "the viewer did not finish loading"
        time.sleep(0.2)
    time.sleep(1.0)  # reports appear once a view has drawn
    return viewer.get_state().views


def vulkan_driver_installed() -> bool:
    folders = (Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d"))
    return any(any(folder.glob("*.json")) for folder in folders if folder.is_dir())


def test_the_viewer_draws_every_view_without_a_problem_and_takes_a_live_stream(
    two_groups: Recorded,
    compose_config: Callable[..., Config],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from rerun.experimental import ViewerClient

    if not vulkan_driver_installed() and os.environ.get("CI") != "true":
        pytest.skip("needs a Vulkan driver: apt-get install mesa-vulkan-drivers (CI installs it)")

    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    spawned = ViewerClient.spawn(
        headless=True,
        port=free_port(),
        hide_welcome_screen=True,
        executable_path=viewer_executable(),
    )
    with spawned as viewer:
        try:
            viewer.open(str(two_groups.path.resolve()))
            for step in (0, 100, two_groups.summary.steps):
                viewer.set_time("step", sequence=step, play_state="paused")
                views = settled_views(viewer)
                problems = {v.name: v.reports for v in views if v.reports}
                assert not problems, f"at step {step}: {problems}"
            names = {v.name for v in views}
            assert {"Troop on the obstacle map M_p", "Smallest separation", "Arrivals"} <= names
            assert {"goal", "obstacle", "neighbour", "composite"} <= names
            assert "Vehicle 3: chosen direction" in names
            shot = tmp_path / "shot.png"
            viewer.save_screenshot(str(shot))
            assert shot.stat().st_size > 10_000

            live = compose_config("scenario.max_steps=15", "record.viewer=connect")
            live.record.viewer_url = viewer.url
            assert live.record.viewer is Viewer.connect
            Recorded(live, None, recording_id="live-test")
            deadline = time.monotonic() + 20
            while True:
                ranges = {
                    r.store_id.split(":")[-1]: {t.name: t.end for t in r.timelines}
                    for r in viewer.get_state().recordings
                }
                if ranges.get("live-test", {}).get("step") == 15:
                    break
                assert time.monotonic() < deadline, f"the live run did not arrive: {ranges}"
                time.sleep(0.2)
        finally:
            viewer.quit()
