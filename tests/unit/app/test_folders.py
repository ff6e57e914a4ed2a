"""Folders troop writes: a run folder holding anything of an earlier run is refused before Hydra
writes into it, names that become folders stay one safe path component."""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import DictConfig, OmegaConf

from troop.app.sweep import SweepCallbacks, job_dirname
from troop.config.rules import safe_name
from troop.errors import ConfigError

EARLIER = [  # what an earlier run leaves in its folder, whatever it recorded
    "run.mcap",
    "run.rrd",
    "run.json",
    "timing.json",
    "metrics.json",
    "vehicles.parquet",
    "vehicles.csv",
    "failed.json",
    "run.log",
    ".hydra",
    "sweep.json",
]


def run_config(folder: Path, name: str = "two_groups") -> DictConfig:
    """What on_run_start sees: the composed config with Hydra's section (the parts it reads)."""
    hydra = {"run": {"dir": str(folder)}, "job": {"name": "run"}, "output_subdir": ".hydra"}
    return OmegaConf.create({"scenario": {"name": name}, "hydra": hydra})


@pytest.mark.parametrize("leftover", EARLIER)
def test_a_folder_with_anything_of_an_earlier_run_is_refused(
    tmp_path: Path, leftover: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Hydra calls on_run_start before it creates the folder and its .hydra/: whatever the
    folder holds then is an earlier run's (record=none leaves only timing.json, run.json, run.log
    and .hydra/)."""
    folder = tmp_path / "run"
    folder.mkdir()
    if leftover == ".hydra":
        (folder / leftover).mkdir()
        (folder / leftover / "config.yaml").write_text("seed: 1\n")
    else:
        (folder / leftover).write_text("{}")
    with pytest.raises(SystemExit) as stop:
        SweepCallbacks().on_run_start(run_config(folder))
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err == (
        f"troop: error: run folder {folder} already holds {leftover} of an earlier run; "
        "choose another hydra.run.dir\n"
    )


def test_a_new_or_empty_folder_is_used(tmp_path: Path) -> None:
    SweepCallbacks().on_run_start(run_config(tmp_path / "new"))
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("the user's own file")
    SweepCallbacks().on_run_start(run_config(tmp_path / "empty"))


@pytest.mark.parametrize("name", ["../../../x", "a/b", "..", ".", "", "x..y", "a b", "/abs"])
def test_a_scenario_name_that_is_not_one_safe_folder_name_is_refused(
    tmp_path: Path, name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(ConfigError, match=r"^scenario\.name: expected a name of letters"):
        safe_name(name, "scenario.name")
    with pytest.raises(SystemExit) as stop:  # before Hydra makes outputs/runs/<name>/...
        SweepCallbacks().on_run_start(run_config(tmp_path / "run", name))
    assert stop.value.code == 2
    assert capsys.readouterr().err.startswith("troop: error: scenario.name: expected")


@pytest.mark.parametrize("name", ["two_groups", "passino", "my-scenario.v2", "A_1"])
def test_ordinary_scenario_names_are_accepted(name: str) -> None:
    safe_name(name, "scenario.name")


@pytest.mark.parametrize(
    ("overrides", "folder"),
    [
        ("planner.n_directions=36,seed=3", "planner.n_directions=36,seed=3"),
        ("scenario.name=../../../x,seed=1", "scenario.name=..%2F..%2F..%2Fx,seed=1"),
        (
            "record.viewer_url=rerun+http://h:1/proxy",
            "record.viewer_url=rerun+http:%2F%2Fh:1%2Fproxy",
        ),
        ("x=a%2Fb", "x=a%252Fb"),  # not the same folder as x=a/b
        ("", "defaults"),  # `-m` without overrides: not the sweep folder itself
    ],
)
def test_a_job_folder_is_one_component_inside_the_sweep(overrides: str, folder: str) -> None:
    assert job_dirname(overrides) == folder
    assert Path(folder).name == folder and folder not in (".", "..")


def test_a_job_folder_name_too_long_for_the_file_system_is_cut_and_kept_apart() -> None:
    long = ",".join(f"scenario.obstacles.key{i}={i}" for i in range(40))
    names = {job_dirname(long), job_dirname(long + "1")}
    assert len(names) == 2
    assert all(len(name.encode()) <= 200 for name in names)
