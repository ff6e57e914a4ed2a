"""Which sweeps get a local Ray that troop starts (troop.app.ray_local.local_ray: the Ray
launcher without an address), and how a sweep finds the processes running its jobs (each job's
lock names its holder while it is held: troop.app.sweep.running_jobs)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest
from omegaconf import OmegaConf

from troop.app.ray_local import local_ray
from troop.app.sweep import job_lock, running_jobs

RAY_LAUNCHER = "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"
JOBLIB_LAUNCHER = "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher"


def launcher(target: str, **init: Any) -> Any:
    return OmegaConf.create({"hydra": {"launcher": {"_target_": target, "ray": {"init": init}}}})


@pytest.mark.parametrize(
    ("config", "local"),
    [
        (launcher(RAY_LAUNCHER, address=None), True),
        (launcher(RAY_LAUNCHER, address="local", num_cpus=2), True),
        (launcher(RAY_LAUNCHER, address="auto"), False),  # a cluster: the launcher connects
        (launcher(RAY_LAUNCHER, address="10.0.0.1:6379"), False),
        (launcher(JOBLIB_LAUNCHER), False),
        (OmegaConf.create({"hydra": {}}), False),
    ],
)
def test_only_the_ray_launcher_without_an_address_gets_a_local_ray(
    config: Any, local: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert (local_ray(config) is not None) == local


def test_ray_address_in_the_environment_is_a_cluster(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RAY_ADDRESS", "10.0.0.1:6379")
    assert local_ray(launcher(RAY_LAUNCHER, address=None)) is None


def test_a_held_job_lock_names_its_process(tmp_path: Path) -> None:
    jobs = [tmp_path / "seed=0", tmp_path / "seed=1"]
    for job in jobs:
        job.mkdir()
    assert running_jobs(tmp_path) == set()
    with job_lock(jobs[0]) as locked:
        assert locked
        assert running_jobs(tmp_path) == {os.getpid()}
        with job_lock(jobs[0]) as again:  # another holder is refused, the name kept
            assert not again
        assert running_jobs(tmp_path) == {os.getpid()}
    assert running_jobs(tmp_path) == set()
    assert (jobs[0] / ".lock").read_text() == ""  # released: it names nobody
    (jobs[1] / ".lock").write_text("4242\n")  # left by a process that was killed holding it
    assert running_jobs(tmp_path) == set()  # not held: nobody runs that job
