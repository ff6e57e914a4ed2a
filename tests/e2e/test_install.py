"""A normal (non-editable) install: the project built into a wheel, installed with --target
into a folder of its own and run from elsewhere, finds its own configs and modules only."""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from omegaconf import OmegaConf
from support.cli import PROJECT, assert_ok, clean_env, output, python, troop
from support.mcap_log import read_log


@dataclass
class Installed:
    site: Path
    env: dict[str, str]
    elsewhere: Path


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    """The project built into a wheel and installed with --target (a copy, so no build/ here)."""
    root = tmp_path_factory.mktemp("install")
    source = root / "src"
    shutil.copytree(
        PROJECT,
        source,
        ignore=shutil.ignore_patterns(
            ".git", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", "outputs", ".venv"
        ),
    )
    wheels, site = root / "wheel", root / "site"
    pip(root, "wheel", "--no-deps", "-w", str(wheels), str(source))
    (wheel,) = wheels.glob("troop-*.whl")
    pip(root, "install", "--no-deps", "--target", str(site), str(wheel))
    elsewhere = root / "elsewhere"
    elsewhere.mkdir()
    return Installed(site, clean_env(PYTHONPATH=str(site)), elsewhere)


def pip(cwd: Path, *args: str) -> None:
    done = python(cwd, "-m", "pip", "--disable-pip-version-check", "-q", *args, timeout=600)
    assert done.returncode == 0, output(done)


def installed_files(installed: Installed) -> dict[str, Any]:
    """What the installed command imports (troop.app.cli: everything `python -m troop.run` runs),
    where each troop module comes from, and where the configs are found."""
    probe = (
        "import json, sys, troop, troop.conf, troop.run, troop.app.cli, troop.app.configs\n"
        "files = {n: getattr(m, '__file__', None) for n, m in sys.modules.items()\n"
        "         if n == 'troop' or n.startswith('troop.')}\n"
        "print(json.dumps({'troop': troop.__file__, 'path': list(troop.__path__),\n"
        "                  'modules': files, 'config_path': troop.app.configs.config_path()}))\n"
    )
    result = python(installed.elsewhere, "-c", probe, env=installed.env)
    assert_ok(result)
    return json.loads(result.stdout)


@pytest.mark.slow
def test_installed_wheel_runs_with_its_own_configs(installed: Installed) -> None:
    run_dir = installed.elsewhere / "run"
    result = troop(
        installed.elsewhere,
        "scenario=passino",
        "scenario.max_steps=5",
        run_dir=run_dir,
        env=installed.env,
    )
    assert_ok(result)
    assert "steps: 5 (max_steps)" in result.stdout
    log = read_log(run_dir / "run.mcap")
    assert log.status == {"status": "complete", "steps": 5, "reason": "max_steps"}
    assert log.config["scenario"]["name"] == "passino"
    hydra_yaml = OmegaConf.load(run_dir / ".hydra" / "hydra.yaml")
    sources = {
        s.provider: f"{s.schema}://{s.path}" for s in hydra_yaml.hydra.runtime.config_sources
    }
    assert sources["main"] == "pkg://troop.conf"

    files = installed_files(installed)
    assert files["config_path"] == "pkg://troop.conf"
    site = installed.site.resolve()
    for name, file in files["modules"].items():
        if file is not None:
            assert Path(file).resolve().is_relative_to(site), (name, file)
    assert Path(files["modules"]["troop.conf"]).resolve().is_relative_to(site)


@pytest.mark.slow
def test_installed_troop_is_the_installed_package(installed: Installed) -> None:
    """`troop.__file__` is inside the install (not None: a namespace package would also pull
    modules from any other `troop/` folder on sys.path, such as the editable checkout)."""
    files = installed_files(installed)
    assert files["troop"] is not None, f"troop is a namespace package over {files['path']}"
    assert Path(files["troop"]).resolve().is_relative_to(installed.site.resolve())
    assert [Path(p).resolve() for p in files["path"]] == [(installed.site / "troop").resolve()]
