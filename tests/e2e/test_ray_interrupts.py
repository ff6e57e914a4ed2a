"""SIGTERM and Ctrl-C to a sweep on a local Ray (`hydra/launcher=ray`, no address): as for
joblib, every running job's run.mcap is finished and marked incomplete (the reason: the signal),
the sweep prints its totals and one error line and exits with 128 + the signal's number, and the
local Ray is shut down: none of its processes is left running. A signal while Ray is still
starting ends the command with one line, and leaves nothing running either."""

from __future__ import annotations

import importlib.util
import signal
import threading
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from support.cli import Cli, Process, interrupt
from support.mcap_log import chunks_on_disk, read_log
from support.sockets import tree

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None, reason="needs the [ray] extra"
)

RAY = ("hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2")
LONG = ("scenario=swarm", "scenario.layout.n_vehicles=100", "scenario.max_steps=100000")
GRID = ("seed=range(0,4)", *LONG, "record.rrd=false", *RAY)  # 4 jobs, 2 at a time
SIGNALS = {  # signal -> (exit status, the logs' reason, what the error line names)
    signal.SIGINT: (130, "KeyboardInterrupt", ""),
    signal.SIGTERM: (143, "SIGTERM", " (SIGTERM)"),
}
SECONDS = 60  # for each wait on the loaded machine (Ray starts in about 10 s)
GONE_SECONDS = 15  # for Ray's processes to end after the command did


def alive(pids: Iterable[int]) -> dict[int, str]:
    """The processes of `pids` still running (not zombies): pid -> command line."""
    running = {}
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        except (OSError, IndexError):
            continue
        if state != "Z":
            running[pid] = cmdline.replace(b"\0", b" ").decode(errors="replace")[:120]
    return running


@contextmanager
def watched(process: Process) -> Iterator[set[int]]:
    """The processes that were ever below the command (its local Ray: GCS, raylet, dashboard,
    agents, workers), sampled from /proc until the command has ended."""
    seen: set[int] = set()

    def sample() -> None:
        while process.poll() is None:
            seen.update(tree(process.pid) - {process.pid})
            time.sleep(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    try:
        yield seen
    finally:
        process.wait()  # (interrupt() killed it if it had not ended)
        sampler.join()


def assert_all_gone(pids: set[int]) -> None:
    """Every process of the command's local Ray has ended (a moment after the command: the
    dashboard's own subprocesses may outlive it briefly)."""
    deadline = time.monotonic() + GONE_SECONDS
    while alive(pids) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not alive(pids), alive(pids)


@pytest.mark.parametrize(
    ("signum", "group"),
    [
        (signal.SIGTERM, False),  # to the sweep's own process, as `timeout` or Kubernetes send it
        (signal.SIGINT, False),
        (signal.SIGINT, True),  # to its process group, as a terminal's Ctrl-C (Ray's GCS, raylet,
    ],  # dashboard and agents get it too; its workers lead groups of their own)
    ids=["SIGTERM", "SIGINT", "Ctrl-C to the group"],
)
def test_a_signal_to_a_local_ray_sweep_finishes_its_jobs_files(
    cli: Cli, signum: signal.Signals, group: bool
) -> None:
    """The signal once both running jobs have a chunk of steps on disk: both logs finished and
    marked incomplete, the two jobs that never started counted as such, no Ray process left."""
    status, reason, named = SIGNALS[signum]
    folder = cli.sweep_dir
    process = cli.start("-m", *GRID, new_session=group)
    with watched(process) as seen:
        try:
            deadline = time.monotonic() + SECONDS
            while sum(chunks_on_disk(log) > 0 for log in folder.glob("*/run.mcap")) < 2:
                assert process.poll() is None, "the sweep ended before it was signalled"
                assert time.monotonic() < deadline, f"no two jobs wrote a chunk within {SECONDS} s"
                time.sleep(0.1)
        except BaseException:
            process.kill()
            raise
        assert alive(seen), "no process of the local Ray was seen"
        out, err = interrupt(process, timeout=SECONDS, signum=signum, group=group)

    assert process.returncode == status, out + err
    assert "Traceback" not in out + err
    assert "SIGTERM received" not in err  # Ray's own handler never ran
    again = "run the same command again to finish it"
    assert err.strip().splitlines()[-1] == f"troop: error: sweep interrupted{named}; {again}", err
    assert f"sweep {folder}: 0 of 4 complete, 0 failed, 2 incomplete, 2 not started" in out, out
    logs = sorted(folder.glob("*/run.mcap"))
    assert len(logs) == 2, logs
    for log in logs:
        state = read_log(log).status  # finished: it has its summary and status
        assert state == {**state, "status": "incomplete", "reason": reason}, log
        assert state["steps"] > 0
    read = cli.stage("read", *logs)
    assert read.returncode == 0, read.stdout + read.stderr
    assert read.stdout.count(f": incomplete ({reason}), ") == 2, read.stdout
    assert_all_gone(seen)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_while_the_local_ray_starts(cli: Cli, signum: signal.Signals) -> None:
    """The signal once Ray's GCS runs, before any job: held until ray.init has returned (a Ray
    cut short would leave its agents running), then one line, status 128 + its number, no run
    folder, and no Ray process left."""
    process = cli.start("-m", "seed=0,1", "scenario.max_steps=40", "record.rrd=false", *RAY)
    with watched(process) as seen:
        try:
            deadline = time.monotonic() + SECONDS
            while not any("gcs_server" in line for line in alive(seen).values()):
                assert process.poll() is None, "the sweep ended before it was signalled"
                assert time.monotonic() < deadline, f"Ray's GCS did not start within {SECONDS} s"
                time.sleep(0.02)
        except BaseException:
            process.kill()
            raise
        out, err = interrupt(process, timeout=SECONDS, signum=signum)

    assert process.returncode == 128 + signum, out + err
    assert "Traceback" not in out + err
    named = "" if signum == signal.SIGINT else f" ({signum.name})"
    message = f"troop: error: interrupted before the run started{named}; no run.mcap written"
    assert err.strip().splitlines()[-1] == message, err
    assert list(cli.sweep_dir.glob("*/run.mcap")) == []
    assert_all_gone(seen)
