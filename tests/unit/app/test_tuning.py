"""troop.app.trials: what a tuning's trials run, and the checks before its first trial."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, open_dict

import troop.app.tune  # noqa: F401  (registers the tuning schema)
from troop.app.trials import (
    TRIAL_FILE,
    check_tuning,
    check_tuning_arguments,
    scenario_config,
    scenario_overrides,
)
from troop.config.schema import ContourPlannerConfig, ObstacleCombine
from troop.errors import UserError


@contextmanager
def tuning(folder: Path, *overrides: str) -> Iterator[DictConfig]:
    """The composed `python -m troop.tune OVERRIDES` (with Hydra's section), in `folder`."""
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(version_base="1.3", config_module="troop.conf"):
            yield compose(
                "tune", [*overrides, f"hydra.sweep.dir={folder}"], return_hydra_config=True
            )
    finally:
        GlobalHydra.instance().clear()


def test_a_scenarios_runs_pin_the_tuned_planner_and_set_the_scenario(tmp_path: Path) -> None:
    given = ["planner=passino", "scenario=two_groups", "planner.w_obstacle=2", "tune.seeds.count=3"]
    overrides = scenario_overrides(given, "paper", "passino")
    assert overrides == [
        "planner.w_obstacle=2",
        "tune.seeds.count=3",
        "planner=paper",
        "scenario=passino",
    ]
    with tuning(tmp_path):
        config = scenario_config("tune", overrides[:2], "paper", "passino")
    assert config.scenario.name == "passino"  # whose own planner would be passino's
    assert isinstance(config.planner, ContourPlannerConfig)
    assert config.planner.obstacle_combine is ObstacleCombine.sum  # the paper's
    assert config.planner.w_obstacle == 2


def test_the_shipped_tuning_of_paper(tmp_path: Path) -> None:
    with tuning(tmp_path, "planner=paper") as config:
        about = check_tuning(config, "tune")
    assert about == {
        "planner": "paper",
        "trials": 24,
        "sampler": "TPESampler seed 0",
        "seeds": [0, 49],
        "scenarios": ["two_groups", "open_field"],
        "searched": [
            "planner.w_obstacle",
            "planner.w_neighbour",
            "planner.neighbour_width",
            "planner.n_directions",
            "planner.contour_radius",
            "planner.perturbation.fraction",
        ],
    }


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["tune.scenarios=[]"], r"^tune.scenarios: expected at least one scenario"),
        (["tune.scenarios=[passino]", "scenario.max_steps=0"], r"^scenario.max_steps: expected"),
        (["tune.seeds.count=0"], r"^tune.seeds.count: expected a finite number >= 1, got 0"),
    ],
)
def test_a_tuning_that_cannot_run_is_refused(
    tmp_path: Path, overrides: list[str], message: str
) -> None:
    with tuning(tmp_path, *overrides) as config, pytest.raises(UserError, match=message):
        check_tuning(config, "tune")


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["scenario=passino"], r"^scenario: a tuning runs tune.scenarios=\[NAME,...\]"),
        (["planner=paper", "seed=3"], r"^seed: a tuning runs tune.seeds"),
    ],
)
def test_what_a_tuning_sets_itself_is_refused(overrides: list[str], message: str) -> None:
    with pytest.raises(UserError, match=message):
        check_tuning_arguments(overrides)
    check_tuning_arguments(["planner=paper", "scenario.max_steps=5", "tune.seeds.first=3"])


def test_a_searched_key_the_planner_lacks_is_refused(tmp_path: Path) -> None:
    with tuning(tmp_path) as config:
        with open_dict(config):
            config.hydra.sweeper.params["planner.w_obstacles"] = "interval(1, 2)"
        with pytest.raises(UserError, match=r"^planner.w_obstacles: not a key of planner=paper"):
            check_tuning(config, "tune")


def test_a_folder_that_holds_a_tuning_is_refused(tmp_path: Path) -> None:
    (tmp_path / "0").mkdir()
    (tmp_path / "0" / TRIAL_FILE).write_text("{}")
    with tuning(tmp_path) as config, pytest.raises(UserError, match="holds an earlier tuning"):
        check_tuning(config, "tune")
