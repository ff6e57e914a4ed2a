"""Results checked against the files they came from: metrics.json is reused only when computed
from the very log and timing beside it (and is what run.json recorded); a log that differs from
run.json's digest is a failed run; no bad sidecar file (metrics.json, run.json, failed.json,
timing.json, .hydra/overrides.yaml) stops the aggregate, which tables every other run."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from support.hand_log import NO_OBSTACLES, hand_scenario, write_log

from pipelines.aggregate import aggregate
from pipelines.aggregate import main as aggregate_main
from pipelines.integrity import digest_entries
from pipelines.metrics import StuckRule, cached, cached_metrics, metrics
from troop.log_contract import DONE_CONFIG, DONE_FILE, DONE_OUTPUTS, RUN_OUTPUTS

WALK = np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[2.0, 0.0]], [[3.0, 0.0]]])  # arrives at step 3


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run folder as a finished run leaves it: run.mcap, timing.json, metrics.json and
    vehicles.*, then run.json with the digest of each."""
    folder = tmp_path_factory.mktemp("finished") / "run"
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[3.0, 0.0]]), NO_OBSTACLES)
    write_log(folder, scenario, WALK, overrides=["seed=0"])
    (folder / "timing.json").write_text(json.dumps({"planner_ms_per_step": 2.5}))
    metrics(folder)
    outputs = digest_entries(folder, sorted(n for n in RUN_OUTPUTS if (folder / n).exists()))
    (folder / DONE_FILE).write_text(json.dumps({DONE_CONFIG: "c0ffee", DONE_OUTPUTS: outputs}))
    return folder


def copy(run: Path, to: Path) -> Path:
    shutil.copytree(run, to)
    return to


def keeping_mtime(path: Path, data: bytes) -> None:
    stat = path.stat()
    path.write_bytes(data)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def flip_bytes(log: Path) -> None:
    """Flip 10 bytes in the middle of the log, its size and modification time kept."""
    data = bytearray(log.read_bytes())
    for i in range(10):
        data[200 + i * (len(data) - 400) // 10] ^= 0xFF
    keeping_mtime(log, bytes(data))


def corrupt(log: Path) -> None:
    """Garbage between the log's two intact ends (its own CRCs fail), the mtime kept."""
    data = bytearray(log.read_bytes())
    data[200:-200] = bytes(b ^ 0x5A for b in data[200:-200])
    keeping_mtime(log, bytes(data))


def rows(folder: Path) -> dict[str, dict[str, object]]:
    runs = pd.read_csv(folder / "runs.csv")
    return {Path(str(r["run"])).name: r for r in runs.to_dict("records")}


# --- the metrics cache -----------------------------------------------------------------------


def test_fresh_metrics_are_reused_without_recomputing(finished: Path, tmp_path: Path) -> None:
    run = copy(finished, tmp_path / "run")
    stamp = (run / "metrics.json").stat().st_mtime_ns
    assert cached(run) == json.loads((run / "metrics.json").read_text())
    assert cached_metrics(run)["steps"] == 3
    assert (run / "metrics.json").stat().st_mtime_ns == stamp  # not written again


@pytest.mark.parametrize(
    "change",
    ["log flipped", "timing changed", "metrics edited", "old run.json", "another rule"],
)
def test_metrics_of_other_files_are_not_reused(finished: Path, tmp_path: Path, change: str) -> None:
    run = copy(finished, tmp_path / "run")
    rule = StuckRule()
    if change == "log flipped":
        flip_bytes(run / "run.mcap")
    elif change == "timing changed":
        keeping_mtime(run / "timing.json", json.dumps({"planner_ms_per_step": 9.5}).encode())
    elif change == "metrics edited":  # a whole, valid metrics.json, but not the run's own
        summary = json.loads((run / "metrics.json").read_text())
        keeping_mtime(run / "metrics.json", json.dumps({**summary, "steps": 99}).encode())
    elif change == "old run.json":
        old = {DONE_CONFIG: "c0ffee", DONE_OUTPUTS: sorted(RUN_OUTPUTS[2:])}
        (run / DONE_FILE).write_text(json.dumps(old))
    else:
        rule = StuckRule(window=2)
    assert cached(run, rule) is None
    if change != "log flipped":
        assert cached_metrics(run, rule)["steps"] == 3  # recomputed from the log


def test_metrics_record_the_digests_of_their_inputs(finished: Path) -> None:
    inputs = json.loads((finished / "metrics.json").read_text())["inputs"]
    recorded = json.loads((finished / DONE_FILE).read_text())[DONE_OUTPUTS]
    assert inputs == {name: recorded[name] for name in ("run.mcap", "timing.json")}


# --- the aggregate: the observed failures ---------------------------------------------------


def test_a_log_with_flipped_bytes_beside_its_metrics_is_a_failed_run(
    finished: Path, tmp_path: Path
) -> None:
    """The issue: 10 flipped bytes, the mtime kept, were listed complete with success=True."""
    sweep = tmp_path / "sweep"
    copy(finished, sweep / "good")
    flip_bytes(copy(finished, sweep / "flipped") / "run.mcap")
    runs, _ = aggregate([sweep])
    table = rows(sweep)
    assert table["good"]["status"] == "complete" and table["good"]["success"]
    assert table["good"]["verified"]
    assert table["flipped"]["status"] == "failed" and not table["flipped"]["verified"]
    assert "run.mcap: changed since the run finished" in str(table["flipped"]["reason"])
    assert len(runs) == 2


@pytest.mark.parametrize("damage", [flip_bytes, corrupt])
def test_a_damaged_log_without_run_json_is_failed_by_its_own_crcs(
    finished: Path, tmp_path: Path, damage: object
) -> None:
    sweep = tmp_path / "sweep"
    run = copy(finished, sweep / "damaged")
    (run / DONE_FILE).unlink()
    damage(run / "run.mcap")  # type: ignore[operator]
    aggregate([sweep])
    row = rows(sweep)["damaged"]
    assert row["status"] == "failed" and "corrupt" in str(row["reason"])


METRICS_VARIANTS = {
    "garbage": b"\x89\x00\xffgarbage",
    "truncated": b'{"metrics_version": 1, "run": "x", "steps": 3, "succ',
    "a list": b"[1, 2, 3]",
    "missing keys": json.dumps({"metrics_version": 1, "steps": 3}).encode(),
    "wrong version": None,  # the run's own metrics.json with metrics_version 0
}


def bad_metrics(run: Path, variant: str) -> None:
    data = METRICS_VARIANTS[variant]
    if data is None:
        summary = json.loads((run / "metrics.json").read_text())
        data = json.dumps({**summary, "metrics_version": 0}).encode()
    keeping_mtime(run / "metrics.json", data)


@pytest.mark.parametrize("variant", sorted(METRICS_VARIANTS))
def test_a_bad_metrics_json_is_recomputed_from_an_intact_log(
    finished: Path, tmp_path: Path, variant: str, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = tmp_path / "sweep"
    copy(finished, sweep / "good")
    bad_metrics(copy(finished, sweep / "bad"), variant)
    assert aggregate_main([str(sweep)]) == 0
    assert capsys.readouterr().out.startswith("2 runs: 2 complete")
    table = rows(sweep)
    assert table["bad"]["status"] == "complete" and table["bad"]["steps"] == 3
    assert table["bad"]["success"] and table["bad"]["verified"]
    assert json.loads((sweep / "bad" / "metrics.json").read_text())["steps"] == 3  # rewritten
    assert table["good"]["status"] == "complete"


@pytest.mark.parametrize("variant", sorted(METRICS_VARIANTS))
def test_a_bad_metrics_json_beside_a_corrupt_log_is_a_failed_run(
    finished: Path, tmp_path: Path, variant: str
) -> None:
    sweep = tmp_path / "sweep"
    copy(finished, sweep / "good")
    run = copy(finished, sweep / "bad")
    bad_metrics(run, variant)
    corrupt(run / "run.mcap")
    assert aggregate_main([str(sweep)]) == 0
    table = rows(sweep)
    assert table["bad"]["status"] == "failed" and "run.mcap" in str(table["bad"]["reason"])
    assert table["good"]["status"] == "complete" and table["good"]["steps"] == 3
    summary = pd.read_csv(sweep / "summary.csv")
    assert (summary["runs"].sum(), summary["complete"].sum()) == (2, 1)


SIDECARS = {  # (file, content, the bad run's status)
    "run.json garbage": (DONE_FILE, b"\x00\xff{{", "complete"),
    "run.json a list": (DONE_FILE, b'["run.mcap"]', "complete"),
    "run.json old layout": (
        DONE_FILE,
        b'{"config_digest": "c", "outputs": ["run.mcap"]}',
        "complete",
    ),
    "failed.json garbage": ("failed.json", b"\xff\xfe not json", "failed"),
    "failed.json a list": ("failed.json", b'["boom"]', "failed"),
    "timing.json garbage": ("timing.json", b"\x00garbage", "complete"),
    "timing.json a list": ("timing.json", b"[2.5]", "complete"),
    "timing.json a word": ("timing.json", b'{"planner_ms_per_step": "fast"}', "complete"),
    "overrides garbage": (".hydra/overrides.yaml", b"- seed: [\x00\xff", "complete"),
    "overrides a scalar": (".hydra/overrides.yaml", b"42", "complete"),
    "overrides a mapping": (".hydra/overrides.yaml", b"seed: 0", "complete"),
    "overrides bad value": (".hydra/overrides.yaml", b"- seed=[unclosed\n", "complete"),
    "overrides huge seed": (
        ".hydra/overrides.yaml",
        b"- seed=1180591620717411303424\n",
        "complete",
    ),
}


@pytest.mark.parametrize("case", sorted(SIDECARS))
def test_a_bad_sidecar_file_never_stops_the_aggregate(
    finished: Path, tmp_path: Path, case: str
) -> None:
    name, data, status = SIDECARS[case]
    sweep = tmp_path / "sweep"
    copy(finished, sweep / "good")
    run = copy(finished, sweep / "bad")
    (run / name).write_bytes(data)
    assert aggregate_main([str(sweep)]) == 0
    table = rows(sweep)
    assert table["good"]["status"] == "complete" and table["good"]["verified"]
    assert table["bad"]["status"] == status
    if status == "failed":
        assert "failed.json" in str(table["bad"]["reason"])
    if name == DONE_FILE:  # nothing verified the log: its own CRCs passed, its metrics recomputed
        assert not table["bad"]["verified"] and table["bad"]["steps"] == 3
    if name == "timing.json":
        assert pd.isna(table["bad"]["planner_ms_per_step"])
        assert table["good"]["planner_ms_per_step"] == 2.5
    assert (sweep / "summary.parquet").exists() and (sweep / "runs.parquet").exists()


def test_aggregate_out_into_a_missing_folder_creates_it(finished: Path, tmp_path: Path) -> None:
    out = tmp_path / "not" / "yet"
    assert aggregate_main([str(finished), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "runs.csv",
        "runs.parquet",
        "summary.csv",
        "summary.parquet",
    ]


def test_aggregate_out_onto_a_file_is_one_clear_error(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("x")
    assert aggregate_main([str(finished), "--out", str(tmp_path / "file")]) == 1
    error = capsys.readouterr().err
    assert error.startswith("pipelines.aggregate: error: ") and "file" in error
    assert error.count("\n") == 1
