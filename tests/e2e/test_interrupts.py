"""Ctrl-C (SIGINT), SIGTERM and SIGHUP to `python -m troop.run`: mid-run, run.mcap is finished
and marked incomplete (the reason names the signal; "KeyboardInterrupt" for Ctrl-C) and the
command exits with 128 + the signal's number; while the command is still starting, it ends with
one line and writes nothing; a signal after the run ended says so, never "sweep"."""

from __future__ import annotations

import contextlib
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from support.cli import Cli, Process, interrupt, output, rerun, start_in_a_terminal
from support.mcap_log import chunks_on_disk, read_log

LONG = ("scenario=swarm", "scenario.layout.n_vehicles=200", "scenario.max_steps=100000")
STARTING = "interrupted before the run started"
SIGNALS = {  # signal -> (exit status, the log's reason, the one-line message's mark)
    signal.SIGINT: (130, "KeyboardInterrupt", "interrupted;"),
    signal.SIGTERM: (143, "SIGTERM", "interrupted (SIGTERM);"),
    signal.SIGHUP: (129, "SIGHUP", "interrupted (SIGHUP);"),
}
FIFO_WAITS = ("wait_for_partner", "fifo_open")  # Linux's wchan while open() waits for a reader


@pytest.mark.parametrize(
    ("signum", "delay"),
    [
        (signal.SIGINT, 0.0),
        (signal.SIGINT, 0.15),
        (signal.SIGINT, 0.3),
        (signal.SIGTERM, 0.15),  # SIGHUP: test_a_terminal_that_hangs_up_finishes_the_run
    ],
)
def test_a_signal_finishes_the_mcap_marked_incomplete(
    cli: Cli, signum: signal.Signals, delay: float
) -> None:
    """The signal `delay` s after run.mcap has grown by a chunk of steps: a finished file,
    nothing lost in it.

    The file first grows when the recorder starts (header, schemas, metadata, written at once);
    it grows again only when a chunk of messages (poses and costs) is flushed: only then is the
    run surely past its first step.
    """
    status, reason, message = SIGNALS[signum]
    mcap = cli.run_dir / "run.mcap"
    process = cli.start(*LONG)
    try:
        deadline, started = time.monotonic() + 60, None
        while started is None or mcap.stat().st_size <= started:
            assert process.poll() is None, "the long run ended before it was interrupted"
            assert time.monotonic() < deadline, "run.mcap did not grow by a chunk within 60 s"
            if started is None and mcap.exists() and mcap.stat().st_size > 0:
                started = mcap.stat().st_size  # the recorder has started
            time.sleep(0.05)
        time.sleep(delay)
    except BaseException:
        process.kill()
        raise
    out, err = interrupt(process, signum=signum)

    assert process.returncode != 0, out + err
    assert "Traceback" not in out + err
    assert "interrupted" in err
    # the interrupt came mid-run: the run's own message, not the one of a command still starting
    assert process.returncode == status, out + err
    assert message in err and "is finished and marked incomplete" in err, err
    assert STARTING not in err, err
    log = read_log(mcap)
    assert log.summary is not None
    assert log.status["status"] == "incomplete"
    assert log.status["reason"] == reason
    assert len(log.poses) > 0
    assert log.status["steps"] <= len(log.poses) <= log.status["steps"] + 1
    assert len(log.costs) == len(log.poses)
    channels = log.summary.channels.values()
    counts = log.summary.statistics.channel_message_counts
    assert {c.topic: counts[c.id] for c in channels if c.id in counts} == {
        topic: len(messages) for topic, messages in log.messages.items()
    }
    check = rerun("mcap", "check", mcap)
    assert check.returncode == 0, output(check)


# --- while starting ---------------------------------------------------------------------------


def caught(pid: int, signum: int) -> bool:
    """Whether the process has a handler for `signum` (bit signum - 1 of SigCgt)."""
    status = Path(f"/proc/{pid}/status").read_text()
    (mask,) = (line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(mask, 16) >> (signum - 1) & 1)


def opening_a_fifo(pid: int) -> bool:
    """Whether the process sleeps in open() of a FIFO, waiting for the other end to open it."""
    return Path(f"/proc/{pid}/wchan").read_text().strip() in FIFO_WAITS


def wait_until(process: Process, condition: Callable[[], bool], what: str) -> None:
    deadline = time.monotonic() + 60
    while not condition():
        assert process.poll() is None, f"the command ended before {what}"
        assert time.monotonic() < deadline, f"not {what} within 60 s"
        time.sleep(0.05)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_starting_is_quiet(cli: Cli, signum: signal.Signals) -> None:
    """A signal while the command is provably still starting: one line, status 128 + its number,
    nothing written.

    The user config dir gives Hydra a logging config (hydra/hydra_logging=fifo) whose file is a
    FIFO nobody reads: opening it for writing blocks. Hydra opens it once it has composed the
    config, before the callbacks, the run folder and the task function (which is where troop
    switches Ctrl-C back to KeyboardInterrupt): so while the open blocks, the run cannot have
    started, and troop.run installed its quiet handler before it imported Hydra. (A FIFO as a
    scenario file would not do: Hydra only loads configs that are regular files.)
    """
    fifo = cli.cwd / "hydra.fifo"
    os.mkfifo(fifo)
    hydra_logging = cli.cwd / "myconf" / "hydra" / "hydra_logging"
    hydra_logging.mkdir(parents=True)
    (hydra_logging / "fifo.yaml").write_text(
        "version: 1\n"
        "handlers:\n"
        f"  fifo: {{class: logging.FileHandler, filename: '{fifo}'}}\n"
        "root: {handlers: [fifo]}\n"
        "disable_existing_loggers: false\n"
    )
    process = cli.start("--config-dir", str(cli.cwd / "myconf"), "hydra/hydra_logging=fifo", *LONG)
    try:
        wait_until(process, lambda: caught(process.pid, signum), f"{signum.name} had a handler")
        wait_until(process, lambda: opening_a_fifo(process.pid), "blocked opening the FIFO")
    except BaseException:
        process.kill()
        raise
    assert not cli.run_dir.exists()  # still starting: no run folder yet
    out, err = interrupt(process, signum=signum)

    assert process.returncode == 128 + signum, out + err
    assert "Traceback" not in out + err
    lines = (out + err).splitlines()
    assert len(lines) == 1 and STARTING in lines[0], out + err
    assert not cli.run_dir.exists()
    assert list(cli.cwd.rglob("run.mcap")) == []


# --- after the run ------------------------------------------------------------------------------

LATE_CALLBACK = """
import os, signal
from hydra.experimental.callback import Callback

class Late(Callback):
    def on_run_end(self, config, **kwargs):  # after the task function returned
        os.kill(os.getpid(), signal.SIGINT)
"""


def test_ctrl_c_after_a_single_run_ended_never_says_sweep(cli: Cli) -> None:
    """Ctrl-C in Hydra's last steps, after `main` returned (a callback of the user's, importable
    from the cwd, sends it): the run is complete, and the one line says so."""
    (cli.cwd / "late.py").write_text(LATE_CALLBACK)
    result = cli("seed=3", "scenario.max_steps=5", "+hydra.callbacks.late._target_=late.Late")
    assert result.returncode == 130, output(result)
    assert "Traceback" not in output(result)
    assert "sweep" not in output(result)
    assert "interrupted after the run ended; its folder is complete" in result.stderr
    assert (cli.run_dir / "run.json").exists()
    assert read_log(cli.run_dir / "run.mcap").status["status"] == "complete"


# --- the terminal goes away --------------------------------------------------------------------


def test_a_terminal_that_hangs_up_finishes_the_run(cli: Cli) -> None:
    """The run's terminal closes mid-run (SIGHUP, then every write to it fails): the log is
    finished and marked incomplete, and the status is still 129."""
    mcap = cli.run_dir / "run.mcap"
    pid, terminal = start_in_a_terminal(cli.cwd, *LONG, run_dir=cli.run_dir)
    try:
        deadline = time.monotonic() + 60
        while chunks_on_disk(mcap) == 0:
            assert time.monotonic() < deadline, "run.mcap held no chunk within 60 s"
            with contextlib.suppress(OSError):
                os.read(terminal, 65536)  # what the run shows on its terminal
            time.sleep(0.05)
    except BaseException:
        os.kill(pid, signal.SIGKILL)
        raise
    finally:
        os.close(terminal)  # hang up
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 129
    log = read_log(mcap)
    assert log.summary is not None
    assert log.status["status"] == "incomplete" and log.status["reason"] == "SIGHUP"
