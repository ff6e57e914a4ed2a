"""Resume trusts integrity, not existence: a sweep job is complete only when its run.json names
the same config and every output it lists still has the sha256 and size it recorded
(troop.app.sweep.job_state). Anything else is redone, never skipped, and never a crash."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from pipelines.integrity import digest_entries, unverified
from troop.app import configs
from troop.app.sweep import composed_digest, job_state
from troop.log_contract import DONE_CONFIG, DONE_FILE, DONE_OUTPUTS, DONE_WALL

CONFIG = "c0ffee"
OUTPUTS = {  # a job's outputs (their content does not matter to resume)
    "run.mcap": bytes(range(256)) * 40,
    "timing.json": b'{"steps": 3}',
    "metrics.json": b'{"steps": 3, "success": true}',
    "vehicles.parquet": b"PAR1...PAR1",
    "vehicles.csv": b"vehicle\n0\n",
}


def finished_job(folder: Path) -> Path:
    """A job folder as a finished run leaves it: its outputs, then run.json with their digests."""
    folder.mkdir()
    for name, data in OUTPUTS.items():
        (folder / name).write_bytes(data)
    done = {
        DONE_CONFIG: CONFIG,
        DONE_OUTPUTS: digest_entries(folder, sorted(OUTPUTS)),
        DONE_WALL: 1.0,
    }
    (folder / DONE_FILE).write_text(json.dumps(done))
    return folder


def keeping_mtime(path: Path, data: bytes) -> None:
    """Write `data` over `path` and give it back its modification time."""
    stat = path.stat()
    path.write_bytes(data)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def test_a_finished_job_is_complete_and_another_configs_is_other(tmp_path: Path) -> None:
    job = finished_job(tmp_path / "job")
    assert unverified(job) is None
    assert job_state(job, CONFIG) == "complete"
    assert job_state(job, "another digest") == "other"
    assert job_state(tmp_path / "never", CONFIG) == "new"


def test_a_log_truncated_after_run_json_is_redone(tmp_path: Path) -> None:
    job = finished_job(tmp_path / "job")
    keeping_mtime(job / "run.mcap", OUTPUTS["run.mcap"][:5000])
    assert job_state(job, CONFIG) == "incomplete"
    assert "run.mcap: 5000 bytes where run.json recorded 10240" in str(unverified(job))


def test_flipped_bytes_in_the_log_with_its_mtime_kept_are_redone(tmp_path: Path) -> None:
    job = finished_job(tmp_path / "job")
    data = bytearray(OUTPUTS["run.mcap"])
    for i in range(10):
        data[1000 + 37 * i] ^= 0xFF  # the same size, the same modification time
    keeping_mtime(job / "run.mcap", bytes(data))
    assert job_state(job, CONFIG) == "incomplete"
    assert "run.mcap: changed since the run finished" in str(unverified(job))


@pytest.mark.parametrize("name", ["metrics.json", "run.mcap", "vehicles.csv"])
def test_a_deleted_output_is_redone(tmp_path: Path, name: str) -> None:
    job = finished_job(tmp_path / "job")
    (job / name).unlink()
    assert job_state(job, CONFIG) == "incomplete"
    assert f"{name}: missing" in str(unverified(job))


def test_a_changed_sidecar_is_redone(tmp_path: Path) -> None:
    job = finished_job(tmp_path / "job")
    keeping_mtime(job / "metrics.json", b'{"steps": 3, "success": fals}')
    assert job_state(job, CONFIG) == "incomplete"


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        (  # an older troop's run.json: outputs by name only, nothing to verify
            json.dumps({DONE_CONFIG: CONFIG, DONE_OUTPUTS: sorted(OUTPUTS), DONE_WALL: 1.0}),
            "no digests",
        ),
        ("\x00\xff garbage \x89", "unreadable"),
        ('{"config_digest": "c0ff', "unreadable"),  # truncated
        (json.dumps([CONFIG]), "not a JSON object"),
        (json.dumps({DONE_CONFIG: CONFIG}), "no valid digests"),
        (json.dumps({DONE_CONFIG: CONFIG, DONE_OUTPUTS: {"run.mcap": "abc"}}), "no valid digests"),
        (  # a file outside the run's own outputs is never read
            json.dumps({DONE_CONFIG: CONFIG, DONE_OUTPUTS: {"../../x": {"sha256": "", "size": 0}}}),
            "no valid digests",
        ),
    ],
    ids=["old layout", "garbage", "truncated", "a list", "no outputs", "bad digest", "outside"],
)
def test_a_run_json_that_verifies_nothing_is_redone(
    tmp_path: Path, text: str, problem: str
) -> None:
    job = finished_job(tmp_path / "job")
    (job / DONE_FILE).write_bytes(text.encode("latin-1"))  # garbage: not UTF-8
    assert job_state(job, CONFIG) == "incomplete"
    assert problem in str(unverified(job))


def test_a_lone_bad_run_json_is_cleared_not_trusted(tmp_path: Path) -> None:
    job = tmp_path / "job"
    job.mkdir()
    (job / DONE_FILE).write_text("[]")
    assert job_state(job, CONFIG) == "incomplete"  # cleared before the job is redone


def test_an_option_that_is_off_does_not_move_a_sweeps_folder() -> None:
    """The sweep folder's digest is of the config as logged: with `scenario.dimensions` (2),
    `safe_passes` (1) and the other options that are off left out, it is the digest of a config
    that never had them (a new option, off, resumes yesterday's sweeps); on, it differs."""
    composed = configs.composed("scenario=two_groups")
    plain = configs.resolved_config(composed)
    assert "dimensions" not in plain["scenario"] and "safe_passes" not in plain["scenario"]
    older = OmegaConf.create(plain)  # the same config without those keys at all
    assert composed_digest(composed) == composed_digest(older)
    passes = configs.composed("scenario=two_groups", "scenario.safe_passes=2")
    assert composed_digest(passes) != composed_digest(composed)
