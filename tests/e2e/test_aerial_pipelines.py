"""Every pipeline stage on 3-D runs (scenario=aerial), end to end: the real CLI runs them (its
metrics stage at the end of each run), then `python -m pipelines.<stage>` in subprocesses:
read, metrics, figures (the top views and the altitudes), aggregate, compare, the sweep figure,
recover on a log cut short, and the integrity checks of a sweep (resume, a changed log)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from support.cli import Cli, Result, troop
from support.mcap_log import read_log

from e2e.test_figures_cli import assert_png, expected_names
from pipelines.read import read_run

AERIAL = ("scenario=aerial", "seed=1", "record.rrd=false")
TRUNCATED = re.compile(r"truncated at step (\d+) \(salvaged (\d+) steps\)")


def ok(result: Result) -> str:
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    return result.stdout


@pytest.fixture(scope="module")
def aerial(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A whole aerial run made by the real CLI (its metrics stage included)."""
    cwd = tmp_path_factory.mktemp("aerial")
    ok(troop(cwd, *AERIAL, run_dir=cwd / "run"))
    return cwd / "run"


def test_the_run_writes_its_metrics_in_3d(aerial: Path) -> None:
    """The metrics the run wrote are those of its 3-D poses: path lengths are the sums of the
    3-D steps, longer than their top views'."""
    summary = json.loads((aerial / "metrics.json").read_text())
    vehicles = pd.read_csv(aerial / "vehicles.csv")
    log = read_run(aerial)
    assert summary["n_vehicles"] == len(vehicles) == log.n_vehicles == 4
    assert summary["steps"] == log.steps == read_log(aerial / "run.mcap").status["steps"]
    steps = np.diff(log.positions, axis=0)
    assert np.ptp(log.positions[..., 2]) > 1.0  # the drones climb and descend
    np.testing.assert_allclose(vehicles["path_length"], np.linalg.norm(steps, axis=-1).sum(0))
    top = np.linalg.norm(steps[..., :2], axis=-1).sum(0)
    assert (vehicles["path_length"] > top).all()
    distance = np.linalg.norm(log.positions[-1] - log.targets, axis=-1)
    np.testing.assert_allclose(vehicles["final_distance"], distance)


def test_read_and_metrics_commands(aerial: Path, cli: Cli) -> None:
    """The metrics command recomputes what the run wrote, byte for byte."""
    assert ", in 3-D, " in ok(cli.stage("read", aerial))
    before = (aerial / "vehicles.csv").read_bytes()
    arrived = json.loads((aerial / "metrics.json").read_text())["arrived"]
    assert f"{arrived} of 4 arrived" in ok(cli.stage("metrics", aerial))
    assert (aerial / "vehicles.csv").read_bytes() == before


def test_the_figures_of_an_aerial_run(aerial: Path, cli: Cli) -> None:
    """The paper's figures (the maps as top views) and the altitudes against time."""
    goals = len(read_run(aerial).world["goals"])
    assert ok(cli.stage("figures", aerial)).strip() == f"{aerial / 'figures'}: {goals + 7} figures"
    written = {path.name for path in (aerial / "figures").iterdir()}
    assert written == {*expected_names(goals), "altitude.png"}
    for path in (aerial / "figures").iterdir():
        assert_png(path)


def cut_log(log: Path, folder: Path) -> Path:
    """A copy of `log` cut half-way into its last chunk (or after its only one), in `folder`."""
    chunks = read_log(log).summary.chunk_indexes
    last = chunks[-1]
    length = last.chunk_length // 2 if len(chunks) > 1 else last.chunk_length
    end = last.chunk_start_offset + length
    folder.mkdir()
    (folder / "run.mcap").write_bytes(log.read_bytes()[:end])
    return folder


def test_a_3d_sweep_through_every_stage(cli: Cli) -> None:
    sweep = cli.sweep_dir
    ok(cli.sweep("scenario=aerial", "seed=0,1", "record.rrd=false"))
    runs = pd.read_parquet(sweep / "runs.parquet")
    assert runs["status"].tolist() == ["complete"] * 2 and runs["verified"].all()
    assert runs["choices.scenario"].tolist() == ["aerial"] * 2
    assert ok(cli.stage("aggregate", sweep)).startswith("2 runs: 2 complete")
    assert "aerial" in ok(cli.stage("compare", sweep))
    table = pd.read_csv(sweep / "compare" / "aerial.csv")
    assert table["complete"].tolist() == [2]
    by_seed = ("--table", sweep / "runs.parquet", "--metric", "success", "--by", "seed")
    assert_png(Path(ok(cli.stage("figures", *by_seed)).strip()))
    # resume: both jobs are complete and verified, so a second sweep skips them
    assert "2 skipped" in ok(cli.sweep("scenario=aerial", "seed=0,1", "record.rrd=false"))
    # a log changed after its run is a failed run, never recomputed
    job = Path(runs["run"].iloc[0])
    data = bytearray((job / "run.mcap").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (job / "run.mcap").write_bytes(bytes(data))
    ok(cli.stage("aggregate", sweep))
    runs = pd.read_parquet(sweep / "runs.parquet").set_index("run")
    assert runs.loc[str(job), "status"] == "failed"
    assert "changed since the run finished" in runs.loc[str(job), "reason"]


def test_a_3d_log_cut_short_is_salvaged_and_recovered(aerial: Path, cli: Cli) -> None:
    cut = cut_log(aerial / "run.mcap", cli.cwd / "cut")
    found = TRUNCATED.search(ok(cli.stage("read", cut)))
    assert found is not None and int(found[1]) <= read_run(aerial).steps
    assert "incomplete (truncated at step" in ok(cli.stage("metrics", cut))
    assert "wrote" in ok(cli.stage("recover", cut))
    recovered = read_run(cut / "run.recovered.mcap")
    assert recovered.dims == 3 and recovered.positions.shape[2] == 3
    assert recovered.steps == int(found[1])
