"""troop.app.submitit: the checks before a submitit sweep starts, and its memory request."""

from __future__ import annotations

import importlib.util

import pytest

from troop.app import submitit
from troop.app.configs import composed
from troop.errors import UserError


def test_a_launcher_that_is_not_installed_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name: None if name == submitit.PLUGIN else real(name)
    )
    for option in ("submitit_slurm", "submitit_local"):
        with pytest.raises(
            UserError, match=rf"hydra/launcher={option}: .* pip install 'troop\[slurm\]'"
        ):
            submitit.check_launcher(option)


def test_slurm_needs_sbatch_and_srun(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(
        submitit.shutil, "which", lambda c: None if c == "srun" else f"/usr/bin/{c}"
    )
    with pytest.raises(UserError, match=r"\(srun not on PATH\)"):
        submitit.check_launcher("submitit_slurm")
    submitit.check_launcher("submitit_local")  # needs no Slurm
    monkeypatch.setattr(submitit.shutil, "which", lambda c: f"/usr/bin/{c}")
    submitit.check_launcher("submitit_slurm")


def test_the_memory_request_grows_with_the_troop() -> None:
    """HEADROOM x the budget's estimate in whole GB: four vehicles ask for 1 GB, 100,000 for
    5 (1.5 x an estimate of 2.7 GB)."""
    small = submitit.memory_gb(composed("scenario=two_groups"))
    overrides = (
        "scenario=swarm",
        "scenario.layout.n_vehicles=100000",
        "scenario.layout.n_groups=8",
    )
    assert small == 1
    assert submitit.memory_gb(composed(*overrides)) == 5


def test_a_job_knows_it_runs_under_submitit(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("SUBMITIT_EXECUTOR", raising=False)
    assert not submitit.in_job()
    monkeypatch.setenv("SUBMITIT_EXECUTOR", "slurm")
    assert submitit.in_job()
