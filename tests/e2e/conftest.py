"""End to end: the real commands in subprocesses, through the one helper `support.cli`.

`cli` runs them from a fresh tmp_path in a clean environment (no HYDRA_FULL_ERROR, no
PYTHONPATH), each run into tmp_path/run and each sweep into tmp_path/sweep. `quick` and
`passino` are two runs shared by every test that only reads them.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from support.cli import Cli, Run, assert_ok, troop
from support.mcap_log import Log

QUICK = ("scenario=two_groups", "seed=3", "scenario.max_steps=30")
PASSINO = ("scenario=passino", "seed=3", "scenario.max_steps=50")


@pytest.fixture
def cli(tmp_path: Path) -> Cli:
    """The CLI and the pipeline stages, run from tmp_path and writing only below it."""
    return Cli(tmp_path)


def shared_run(tmp_path_factory: pytest.TempPathFactory, name: str, args: tuple[str, ...]) -> Run:
    cwd = tmp_path_factory.mktemp(name)
    return Run(args, troop(cwd, *args, run_dir=cwd / "run"), cwd / "run")


@pytest.fixture(scope="session")
def quick(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """two_groups, seed 3, 30 steps."""
    return shared_run(tmp_path_factory, "quick", QUICK)


@pytest.fixture(scope="session")
def passino(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """Passino's single vehicle (max-combined obstacles, squared goal cost, clamp at start)."""
    return shared_run(tmp_path_factory, "passino", PASSINO)


@pytest.fixture(scope="session")
def quick_log(quick: Run) -> Log:
    assert_ok(quick.result)
    return quick.log()


@pytest.fixture(scope="session", params=["two_groups", "passino"])
def any_log(request: pytest.FixtureRequest) -> Log:
    run: Run = request.getfixturevalue("quick" if request.param == "two_groups" else "passino")
    assert_ok(run.result)
    return run.log()
