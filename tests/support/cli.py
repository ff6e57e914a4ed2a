"""The one way tests run a command in a subprocess: the real `python -m troop.run`, a pipeline
stage (`python -m pipelines.<stage>`), any other Python, or the `rerun` CLI.

Every command runs in `clean_env()`: without HYDRA_FULL_ERROR and PYTHONPATH, which change what
Hydra and Python print. `Cli` binds these to one folder (the e2e `cli` fixture: tmp_path), so
that every run and sweep it starts writes only below it.
"""

from __future__ import annotations

import os
import pty
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from support.mcap_log import Log, read_log

PROJECT = Path(__file__).resolve().parents[2]
RUN, SWEEP = Path("run"), Path("sweep")  # a Cli's run and sweep folders, relative to its cwd

Result = subprocess.CompletedProcess[str]
Process = subprocess.Popen[str]


def clean_env(**extra: str) -> dict[str, str]:
    """The environment without settings that change Hydra's or Python's error output."""
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "PYTHONPATH")}
    env.update(extra)
    return env


def command(*args: str, run_dir: Path | None = None, sweep_dir: Path | None = None) -> list[str]:
    """`python -m troop.run *args`, into `run_dir` / `sweep_dir` when given."""
    folders = [f"hydra.run.dir={run_dir}"] if run_dir is not None else []
    folders += [f"hydra.sweep.dir={sweep_dir}"] if sweep_dir is not None else []
    return [sys.executable, "-m", "troop.run", *args, *folders]


def execute(
    argv: list[str], cwd: Path, env: dict[str, str] | None = None, timeout: float = 120
) -> Result:
    """Run `argv` to its end from `cwd`, its output captured as text."""
    return subprocess.run(
        argv,
        cwd=cwd,
        env=clean_env() if env is None else env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def troop(
    cwd: Path,
    *args: str,
    run_dir: Path | None = None,
    sweep_dir: Path | None = None,
    env: dict[str, str] | None = None,
    timeout: float = 120,
) -> Result:
    """Run the CLI with `args` (overrides, `-m`, `--config-dir DIR`) from `cwd`."""
    argv = command(*args, run_dir=run_dir, sweep_dir=sweep_dir)
    return execute(argv, cwd, env, timeout)


def start(
    cwd: Path,
    *args: str,
    run_dir: Path | None = None,
    sweep_dir: Path | None = None,
    env: dict[str, str] | None = None,
    new_session: bool = False,
) -> Process:
    """Start the CLI without waiting for it (to interrupt it, or to run two at once); with
    `new_session`, as the leader of a process group of its own (for a signal to the group, as a
    terminal's Ctrl-C is sent)."""
    return subprocess.Popen(
        command(*args, run_dir=run_dir, sweep_dir=sweep_dir),
        cwd=cwd,
        env=clean_env() if env is None else env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=new_session,
    )


def start_in_a_terminal(cwd: Path, *args: str, run_dir: Path | None = None) -> tuple[int, int]:
    """Start the CLI on a pseudo-terminal of its own, as the leader of its session: (its pid,
    the terminal's other end). Closing that end hangs the terminal up: the command gets SIGHUP,
    and its writes to the terminal fail from then on."""
    argv = command(*args, run_dir=run_dir)
    pid, terminal = pty.fork()
    if pid == 0:  # the child: become the command (never go on as the test process)
        try:
            os.chdir(cwd)
            os.execve(argv[0], argv, clean_env())
        finally:
            os._exit(127)
    return pid, terminal


def interrupt(
    process: Process, timeout: float = 60, signum: int = signal.SIGINT, group: bool = False
) -> tuple[str, str]:
    """Ctrl-C (SIGINT), or `signum`, to a started command: its (stdout, stderr) once it has
    ended. With `group`, to its process group (it must lead one: start(new_session=True)), as a
    terminal sends Ctrl-C."""
    if group:
        os.killpg(process.pid, signum)
    else:
        process.send_signal(signum)
    try:
        return process.communicate(timeout=timeout)
    finally:
        process.kill()


def python(
    cwd: Path, *args: str | Path, env: dict[str, str] | None = None, timeout: float = 120
) -> Result:
    """`python *args` from `cwd` (`-m pipelines.figures ...`, `-c CODE`, `-m pip ...`)."""
    return execute([sys.executable, *map(str, args)], cwd, env, timeout)


def stage(cwd: Path, name: str, *args: str | Path, timeout: float = 120) -> Result:
    """A pipeline stage's command: `python -m pipelines.<name> *args`."""
    return python(cwd, "-m", f"pipelines.{name}", *args, timeout=timeout)


def rerun_cli() -> str:
    found = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    assert found, "the `rerun` CLI (rerun-sdk, a test dependency) is not installed"
    return found


def rerun(*args: str | Path, timeout: float = 120) -> Result:
    """The `rerun` CLI: `rerun mcap check FILE`, `rerun rrd verify FILE`, ..."""
    return execute([rerun_cli(), *map(str, args)], Path.cwd(), timeout=timeout)


def output(result: Result) -> str:
    return result.stdout + result.stderr


def assert_ok(result: Result) -> None:
    assert result.returncode == 0, output(result)
    assert "Traceback" not in output(result)


@dataclass
class Run:
    """A finished run of the CLI and its folder."""

    args: tuple[str, ...]
    result: Result
    folder: Path

    @property
    def mcap(self) -> Path:
        return self.folder / "run.mcap"

    def log(self) -> Log:
        return read_log(self.mcap)


@dataclass
class Cli:
    """The CLI and the pipeline stages run from `cwd`, each run into `cwd/run` and each sweep
    into `cwd/sweep` unless told otherwise."""

    cwd: Path
    env: dict[str, str] = field(default_factory=clean_env)

    @property
    def run_dir(self) -> Path:
        return self.cwd / RUN

    @property
    def sweep_dir(self) -> Path:
        return self.cwd / SWEEP

    def folders(self, run_dir: Path | None, sweep_dir: Path | None) -> dict[str, Path | None]:
        """Folders relative to cwd; sweep_dir=None leaves hydra.sweep.dir to the project's
        config (a folder under cwd/outputs/multirun named after the sweep)."""
        return {
            "run_dir": self.cwd / run_dir if run_dir is not None else None,
            "sweep_dir": self.cwd / sweep_dir if sweep_dir is not None else None,
        }

    def __call__(
        self,
        *args: str,
        run_dir: Path | None = RUN,
        sweep_dir: Path | None = SWEEP,
        timeout: float = 120,
    ) -> Result:
        """`python -m troop.run *args` to its end."""
        folders = self.folders(run_dir, sweep_dir)
        return troop(self.cwd, *args, **folders, env=self.env, timeout=timeout)

    def sweep(self, *args: str, sweep_dir: Path | None = SWEEP, timeout: float = 300) -> Result:
        """`python -m troop.run -m *args` to its end."""
        return self("-m", *args, sweep_dir=sweep_dir, timeout=timeout)

    def start(
        self,
        *args: str,
        run_dir: Path | None = RUN,
        sweep_dir: Path | None = SWEEP,
        new_session: bool = False,
    ) -> Process:
        """`python -m troop.run *args`, started and left running."""
        folders = self.folders(run_dir, sweep_dir)
        return start(self.cwd, *args, **folders, env=self.env, new_session=new_session)

    def stage(self, name: str, *args: str | Path, timeout: float = 120) -> Result:
        """`python -m pipelines.<name> *args`."""
        return stage(self.cwd, name, *args, timeout=timeout)

    def python(self, *args: str | Path, timeout: float = 120) -> Result:
        return python(self.cwd, *args, env=self.env, timeout=timeout)
