"""Results you can trust, through the real commands: run.json records the sha256 and size of
every output; the aggregate lists a log that differs from it as failed and survives any bad
sidecar file; resume redoes a job whose outputs are not what its run wrote."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pandas as pd
from support.cli import Cli, Run, assert_ok

QUICK = ("scenario.max_steps=40", "record.rrd=false")


def keeping_mtime(path: Path, data: bytes) -> None:
    stat = path.stat()
    path.write_bytes(data)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def flip_ten_bytes(log: Path) -> None:
    data = bytearray(log.read_bytes())
    for i in range(10):
        data[len(data) // 3 + 101 * i] ^= 0xFF
    keeping_mtime(log, bytes(data))


def by_name(table: Path) -> dict[str, dict[str, object]]:
    runs = pd.read_csv(table)
    return {Path(str(r["run"])).name: r for r in runs.to_dict("records")}


def test_a_run_records_the_digest_of_every_output(quick: Run) -> None:
    assert_ok(quick.result)
    outputs = json.loads((quick.folder / "run.json").read_text())["outputs"]
    assert sorted(outputs) == sorted(
        ["run.mcap", "run.rrd", "timing.json", "metrics.json", "vehicles.parquet", "vehicles.csv"]
    )
    for name, entry in outputs.items():
        assert entry["size"] == (quick.folder / name).stat().st_size
        assert len(entry["sha256"]) == 64
    metrics = json.loads((quick.folder / "metrics.json").read_text())
    assert metrics["inputs"]["run.mcap"] == outputs["run.mcap"]


def test_aggregate_fails_a_changed_log_survives_bad_metrics_and_creates_its_out(
    quick: Run, cli: Cli
) -> None:
    """The issue: a log with 10 flipped bytes (mtime kept) beside its metrics.json was listed
    complete with success=True; a garbage or JSON-list metrics.json crashed the aggregate, as
    did --out into a folder that does not exist."""
    assert_ok(quick.result)
    runs = cli.cwd / "runs"
    for name in ("good", "flipped", "garbage", "list"):
        shutil.copytree(quick.folder, runs / name)
    flip_ten_bytes(runs / "flipped" / "run.mcap")
    keeping_mtime(runs / "garbage" / "metrics.json", b"\x89\x00\xff not json")
    keeping_mtime(runs / "list" / "metrics.json", b"[1, 2]")
    result = cli.stage("aggregate", runs, "--out", "tables/new")
    assert_ok(result)
    assert "failed: " in result.stdout and "changed since the run finished" in result.stdout
    table = by_name(cli.cwd / "tables" / "new" / "runs.csv")
    assert table["flipped"]["status"] == "failed" and not table["flipped"]["verified"]
    good = table["good"]
    for name in ("garbage", "list"):  # recomputed from the intact log: the good run's metrics
        assert table[name]["status"] == "complete" and table[name]["verified"]
        assert (table[name]["steps"], table[name]["arrived"]) == (good["steps"], good["arrived"])
    assert (cli.cwd / "tables" / "new" / "summary.parquet").exists()


def test_resume_redoes_a_job_whose_outputs_are_not_what_its_run_wrote(cli: Cli) -> None:
    """The issue: a job whose run.mcap was truncated after run.json was written was "skipped:
    complete" on every re-run, while the sweep's own table listed it as failed."""
    folder = cli.sweep_dir
    grid = ("seed=range(0,4)", *QUICK)
    assert_ok(cli.sweep(*grid))
    jobs = {int(p.parent.name.rsplit("=", 1)[1]): p.parent for p in folder.glob("*/run.json")}
    logs = {seed: (job / "run.mcap").read_bytes() for seed, job in jobs.items()}
    keeping_mtime(jobs[0] / "run.mcap", logs[0][: len(logs[0]) // 2])  # truncated
    flip_ten_bytes(jobs[1] / "run.mcap")  # flipped, the size and mtime kept
    (jobs[2] / "metrics.json").unlink()  # a missing output
    done = json.loads((jobs[3] / "run.json").read_text())  # an older troop's run.json
    (jobs[3] / "run.json").write_text(json.dumps({**done, "outputs": sorted(done["outputs"])}))

    again = cli.sweep(*grid)
    assert_ok(again)
    assert "4 of 4 complete, 0 failed, 0 incomplete, 0 not started" in again.stdout
    for seed, job in sorted(jobs.items()):
        assert "redoing an incomplete run" in (job / "run.log").read_text(), seed
        assert (job / "run.mcap").read_bytes() == logs[seed]  # redone: the same bytes again
        assert isinstance(json.loads((job / "run.json").read_text())["outputs"], dict)
    table = by_name(folder / "runs.csv")
    assert all(row["status"] == "complete" and row["verified"] for row in table.values())

    third = cli.sweep(*grid)  # now verified: nothing is redone
    assert_ok(third)
    for job in jobs.values():
        assert (
            (job / "run.log")
            .read_text()
            .rstrip()
            .endswith("skipped: complete with the same config")
        )
