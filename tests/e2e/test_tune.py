"""`python -m troop.tune` and `python -m troop.tuned` end to end: a tiny tuning (4 trials of a
short trip through Passino's world, 2 seeds each) in which some trials draw an impossible
contour radius: those fail with one line each and the tuning goes on; the same tuning again
gives the same trials; its best trial becomes a planner config that composes."""

from __future__ import annotations

import json
import shlex
from pathlib import Path
from typing import Any

import pytest
import yaml
from support.cli import Result, assert_ok, python

from troop.app.configs import compose_config

TINY = (
    "planner=paper",
    "tune.scenarios=[passino]",
    "tune.seeds.count=2",
    "scenario.goals=[[8.0,8.0]]",  # from (5, 5): a trip of some 30 steps
    "scenario.goal_tolerance=1.0",  # Passino's world has none: no vehicle would ever arrive
    "scenario.max_steps=100",
    "planner.contour_radius=choice(-1.0,1.0)",  # replaces the shipped space's interval
    "hydra.sweeper.n_trials=4",  # the sampler's seed 0 draws -1.0 for trials 1 and 2
)
REASON = "planner.contour_radius: expected a finite number > 0, got -1.0"


def tune(cwd: Path, folder: str) -> Result:
    return python(cwd, "-m", "troop.tune", *TINY, f"hydra.sweep.dir={folder}")


def trials(folder: Path) -> list[dict[str, Any]]:
    return [json.loads((folder / str(n) / "trial.json").read_text()) for n in range(4)]


def results(folder: Path) -> dict[str, Any]:
    found = yaml.safe_load((folder / "optimization_results.yaml").read_text())
    assert isinstance(found, dict)
    return found


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cwd = tmp_path_factory.mktemp("tune")
    result = tune(cwd, "a")
    assert_ok(result)
    assert "4 trials (2 failed); best trial" in result.stdout
    failed = [trial for trial in trials(cwd / "a") if trial["state"] == "failed"]
    assert [trial["trial"] for trial in failed] == [1, 2]
    assert [trial["error"] for trial in failed] == [REASON, REASON]
    # one line per failed trial on stderr, nothing else (Optuna's and the sweeper's are off)
    assert result.stderr.splitlines() == [f"troop: trial {n} failed: {REASON}" for n in (1, 2)]
    return cwd / "a"


def test_the_same_tuning_gives_the_same_trials(tiny: Path) -> None:
    assert_ok(tune(tiny.parent, "b"))
    assert trials(tiny.parent / "b") == trials(tiny)  # the same values, the same objectives
    assert results(tiny.parent / "b") == results(tiny)
    complete = [trial for trial in trials(tiny) if trial["state"] == "complete"]
    best = max(complete, key=lambda trial: trial["objective"])
    assert results(tiny)["best_value"] == best["objective"]
    params = results(tiny)["best_params"]
    assert params["planner.contour_radius"] == 1.0
    assert f"planner.w_obstacle={params['planner.w_obstacle']}" in best["overrides"]


def test_the_best_trial_becomes_a_planner_config_that_composes(tiny: Path) -> None:
    conf = tiny.parent / "conf"
    out = conf / "planner" / "tiny_tuned.yaml"  # not a shipped name: the shipped one would win
    out.parent.mkdir(parents=True)
    assert_ok(python(tiny.parent, "-m", "troop.tuned", tiny, "--out", out))
    text = out.read_text()
    assert text.startswith(f"# planner=paper tuned by `python -m troop.tune {shlex.join(TINY)}")
    assert "# 4 trials (2 failed), TPESampler seed 0, seeds 0..1 on passino;" in text
    config = compose_config("planner=tiny_tuned", f"hydra.searchpath=[file://{conf}]")
    planner = config.planner
    tuned = {f"planner.{key}": value for key, value in vars(planner).items()}
    tuned["planner.perturbation.fraction"] = planner.perturbation.fraction
    params = results(tiny)["best_params"]
    assert {key: tuned[key] for key in params} == params
    assert planner.w_goal == 1.0 and planner.neighbour_cutoff == 4.0  # the rest is paper's


def test_a_tuning_without_a_folder_goes_to_outputs_tune_planner(tmp_path: Path) -> None:
    """The shipped sweep folder names the planner's choice (${hydra:runtime.choices.planner})."""
    result = python(tmp_path, "-m", "troop.tune", *TINY[:-1], "hydra.sweeper.n_trials=1")
    assert_ok(result)
    (folder,) = (tmp_path / "outputs" / "tune" / "paper").iterdir()
    assert (folder / "optimization_results.yaml").is_file()
