"""The figures stage end to end: real runs through `python -m troop.run`, then the real
`python -m pipelines.figures` on them, both in subprocesses; the sweep figure from a hand-built
aggregate table. PNGs are read back with matplotlib.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest
from matplotlib.image import imread
from support.cli import Cli, Result, troop
from support.figures import expected_names
from support.tables import sweep_table

from pipelines.sweep_figure import complete_rows, summarise

RUNS = {
    "two_groups": ("scenario=two_groups", "scenario.max_steps=40", "record.rrd=false"),
    "passino": ("scenario=passino", "scenario.max_steps=60", "record.rrd=false"),
}

GOALS = {"two_groups": 2, "passino": 1}

ERROR = "pipelines.figures: error: "


def assert_png(path: Path) -> None:
    """A real PNG of a sensible size that is not blank."""
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    image = imread(path)
    height, width, channels = image.shape
    assert 400 <= height <= 3000 and 400 <= width <= 3000, (path, image.shape)
    assert channels in (3, 4)
    assert image[..., :3].std() > 0.05, f"{path} looks blank"


def assert_one_line_error(result: Result, *words: str) -> None:
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(ERROR), result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0], lines[0]


def tree(folder: Path) -> set[Path]:
    return set(folder.rglob("*"))


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A short two_groups run and a short passino run, made by the real CLI."""
    root = tmp_path_factory.mktemp("runs")
    folders = {}
    for name, overrides in RUNS.items():
        folder = root / name
        result = troop(root, *overrides, run_dir=folder)
        assert result.returncode == 0, result.stderr
        assert (folder / "run.mcap").is_file()
        folders[name] = folder
    return folders


# --- a run's figures ----------------------------------------------------------------------------


def test_every_figure_of_both_runs(runs: dict[str, Path], cli: Cli) -> None:
    """A run folder and a run.mcap path both work; figures go to the log's folder."""
    paths = (runs["two_groups"], runs["passino"] / "run.mcap")
    result = cli.stage("figures", *paths)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    for name, folder in runs.items():
        written = {path.name for path in (folder / "figures").iterdir()}
        assert written == expected_names(GOALS[name])  # and no temporary files left behind
        for path in (folder / "figures").iterdir():
            assert_png(path)


def test_bad_path_among_good_ones_fails_alone(runs: dict[str, Path], cli: Cli) -> None:
    folder = cli.cwd / "copy"
    folder.mkdir()
    shutil.copy(runs["passino"] / "run.mcap", folder / "run.mcap")
    result = cli.stage("figures", cli.cwd / "missing", folder)
    assert_one_line_error(result, "missing")
    assert {p.name for p in (folder / "figures").iterdir()} == expected_names(1)
    assert not (cli.cwd / "missing").exists()


def test_missing_folder(cli: Cli) -> None:
    before = tree(cli.cwd)
    result = cli.stage("figures", cli.cwd / "no_such_run")
    assert_one_line_error(result, "no_such_run", "no such file")
    assert tree(cli.cwd) == before


def test_file_that_is_not_mcap(cli: Cli) -> None:
    (cli.cwd / "run.mcap").write_text("not a log\n")
    before = tree(cli.cwd)
    result = cli.stage("figures", cli.cwd)
    assert_one_line_error(result, "not an MCAP file")
    assert tree(cli.cwd) == before


def test_truncated_log(runs: dict[str, Path], cli: Cli) -> None:
    data = (runs["passino"] / "run.mcap").read_bytes()
    (cli.cwd / "run.mcap").write_bytes(data[: len(data) // 2])
    before = tree(cli.cwd)
    result = cli.stage("figures", cli.cwd / "run.mcap")
    assert_one_line_error(result, "truncated")
    assert tree(cli.cwd) == before


def test_no_arguments_is_a_usage_error(cli: Cli) -> None:
    result = cli.stage("figures")
    assert result.returncode == 2
    assert "usage:" in result.stderr and "Traceback" not in result.stderr
    assert cli.stage("figures", "--help").returncode == 0


def test_does_not_import_the_simulator(cli: Cli) -> None:
    """Of troop, the figures stage loads only the leaves it may use (the log contract and
    atomic writing, see troop/__init__.py, and the kernel pins that importing troop runs), and
    neither Hydra nor the simulator."""
    check = (
        "import sys, pipelines.figures; "
        "troop = sorted(m for m in sys.modules if m == 'troop' or m.startswith('troop.')); "
        "leaves = {'troop', 'troop.log_contract', 'troop.atomic', 'troop.kernels'}; "
        "assert set(troop) <= leaves, troop; "
        "assert 'hydra' not in sys.modules"
    )
    result = cli.python("-c", check)
    assert result.returncode == 0, result.stderr


# --- the sweep figure ---------------------------------------------------------------------------


@pytest.fixture
def table(cli: Cli) -> Path:
    path = cli.cwd / "sweep" / "runs.parquet"
    path.parent.mkdir()
    sweep_table().to_parquet(path, index=False)
    return path


def test_sweep_figure_cli(table: Path, cli: Cli) -> None:
    result = cli.stage(
        "figures", "--table", table, "--metric", "success", "--by", "planner.n_directions"
    )
    assert result.returncode == 0, result.stderr
    out = table.parent / "figures" / "success_by_planner.n_directions.png"
    assert {p.name for p in out.parent.iterdir()} == {out.name}
    assert_png(out)
    chosen = table.parent / "elsewhere" / "makespan.png"
    result = cli.stage(
        "figures",
        "--table",
        table,
        "--metric",
        "makespan",
        "--by",
        "planner.n_directions",
        "--out",
        chosen,
    )
    assert result.returncode == 0, result.stderr
    assert_png(chosen)


def test_a_sensing_sweep_draws_success_by_sensing_range(cli: Cli) -> None:
    """The sweep's own figure is success against its swept dotted key, full knowledge (null)
    included; the same figure by hand with --by sensing.range."""
    folder = cli.sweep_dir
    grid = ("scenario=unknown", "sensing.range=null,2", "seed=0", "scenario.max_steps=20")
    result = cli.sweep(*grid, "record.rrd=false")
    assert result.returncode == 0, result.stderr
    assert "figures/success_by_sensing.range.png" in result.stdout
    assert_png(folder / "figures" / "success_by_sensing.range.png")
    table = pd.read_parquet(folder / "runs.parquet")
    rows, boolean = complete_rows(table, "success", "sensing.range", folder)
    summary = summarise(rows, "success", "sensing.range", boolean)
    assert summary.index[0] == 2.0 and pd.isna(summary.index[1])  # null: a value of its own
    assert summary["n"].tolist() == [1, 1]
    by_hand = folder / "by_hand.png"
    result = cli.stage(
        "figures",
        "--table",
        folder / "runs.parquet",
        "--metric",
        "success",
        "--by",
        "sensing.range",
        "--out",
        by_hand,
    )
    assert result.returncode == 0, result.stderr
    assert_png(by_hand)


@pytest.mark.parametrize(
    ("metric", "by", "words"),
    [
        ("success", "planner.no_such_key", ["no column 'planner.no_such_key'", "columns:"]),
        ("no_such_metric", "planner.n_directions", ["no column 'no_such_metric'"]),
        ("reason", "planner.n_directions", ["'reason'", "not boolean or numeric"]),
    ],
)
def test_sweep_figure_errors(table: Path, metric: str, by: str, words: list[str], cli: Cli) -> None:
    before = tree(cli.cwd)
    result = cli.stage("figures", "--table", table, "--metric", metric, "--by", by)
    assert_one_line_error(result, str(table), *words)
    assert tree(cli.cwd) == before


def test_sweep_table_that_is_not_parquet(cli: Cli) -> None:
    (cli.cwd / "runs.parquet").write_text("run,status\n")
    result = cli.stage(
        "figures", "--table", cli.cwd / "runs.parquet", "--metric", "success", "--by", "seed"
    )
    assert_one_line_error(result, "not a readable table")
    assert not (cli.cwd / "figures").exists()
