"""Fault injection: SIGINT, SIGTERM and SIGKILL at random steps of many long runs, and bad files
into every per-run pipeline stage.

Every log a signal leaves is readable and never complete: finished and marked incomplete after
SIGINT or SIGTERM (`rerun mcap check` passes), salvaged up to its last intact chunk after SIGKILL
(`truncated at step K (salvaged K steps)`, and `pipelines.recover` makes a valid file of it); the
metrics stage says incomplete for each. The randomness is seeded: the same signals and delays on
every run of the test (the steps they land on depend on the machine's speed).
"""

from __future__ import annotations

import random
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli, Process, interrupt, output, rerun
from support.hand_log import CONFIG, NO_OBSTACLES, hand_header, hand_scenario, write_log
from support.mcap_log import chunks_on_disk, first_chunk_offset, read_log

from troop.record.mcap.recorder import McapRecorder
from troop.record.recorder import RunOutcome

LONG = ("scenario=swarm", "scenario.layout.n_vehicles=200", "scenario.max_steps=100000")
RUNS = 9  # 3 of each signal
AT_ONCE = 3  # runs started together
SEED = 9
TRUNCATED = re.compile(r"truncated at step (\d+) \(salvaged (\d+) steps\)")
STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -9}
REASON = {signal.SIGINT: "KeyboardInterrupt", signal.SIGTERM: "SIGTERM"}


def wait_for_a_chunk(process: Process, log: Path) -> None:
    """Until the log holds a whole chunk: the steps have started reaching the disk."""
    deadline = time.monotonic() + 90
    while chunks_on_disk(log) == 0:
        assert process.poll() is None, "the long run ended before it was interrupted"
        assert time.monotonic() < deadline, f"{log} held no chunk within 90 s"
        time.sleep(0.05)


def signal_runs(cli: Cli, plan: list[tuple[signal.Signals, float]]) -> list[tuple[Path, str]]:
    """Start the runs AT_ONCE at a time, each signalled `delay` s after its first chunk; their
    folders and stderr."""
    done: list[tuple[Path, str]] = []
    for start in range(0, len(plan), AT_ONCE):
        batch = list(enumerate(plan[start : start + AT_ONCE], start))
        started = [(i, s, d, cli.start(*LONG, run_dir=Path(f"run{i}"))) for i, (s, d) in batch]
        for i, signum, delay, process in started:
            folder = cli.cwd / f"run{i}"
            try:
                wait_for_a_chunk(process, folder / "run.mcap")
                time.sleep(delay)
            except BaseException:
                for *_, other in started:
                    other.kill()
                raise
            _, err = interrupt(process, signum=signum)
            assert process.returncode == STATUS[signum], (signum, err)
            assert "Traceback" not in err, err
            done.append((folder, err))
    return done


def test_signals_at_random_steps_leave_readable_logs_never_complete(cli: Cli) -> None:
    rng = random.Random(SEED)
    signals = [signal.SIGINT, signal.SIGTERM, signal.SIGKILL] * (RUNS // 3)
    rng.shuffle(signals)
    plan = [(signum, rng.uniform(0.0, 1.0)) for signum in signals]
    folders = signal_runs(cli, plan)

    logs = [folder / "run.mcap" for folder, _ in folders]
    read = cli.stage("read", *logs)
    assert read.returncode == 0, output(read)
    described = dict(zip(logs, read.stdout.splitlines(), strict=True))
    killed = []
    for (folder, err), (signum, _) in zip(folders, plan, strict=True):
        log = folder / "run.mcap"
        assert described[log].startswith(f"{log}: incomplete ("), described[log]
        if signum == signal.SIGKILL:
            match = TRUNCATED.search(described[log])
            assert match and match[1] == match[2], described[log]
            killed.append(folder)
            continue
        mark = "interrupted;" if signum == signal.SIGINT else "interrupted (SIGTERM);"
        assert f"{mark} {log} is finished and marked incomplete" in err, err
        logged = read_log(log)
        assert logged.summary is not None
        assert logged.status["status"] == "incomplete"
        assert logged.status["reason"] == REASON[signum]
        assert logged.status["steps"] <= len(logged.poses) <= logged.status["steps"] + 1
        check = rerun("mcap", "check", log)
        assert check.returncode == 0, output(check)

    computed = cli.stage("metrics", *(folder for folder, _ in folders))
    assert computed.returncode == 0, output(computed)
    lines = computed.stdout.splitlines()
    assert len(lines) == RUNS
    for line, (signum, _) in zip(lines, plan, strict=True):
        assert ": incomplete (" in line, line
        if signum == signal.SIGKILL:
            assert TRUNCATED.search(line), line
        else:
            assert f"({REASON[signum]})" in line, line

    recovered = cli.stage("recover", *killed)
    assert recovered.returncode == 0, output(recovered)
    for folder in killed:
        check = rerun("mcap", "check", folder / "run.recovered.mcap")
        assert check.returncode == 0, output(check)
        status = read_log(folder / "run.recovered.mcap").status
        assert status["status"] == "incomplete" and TRUNCATED.fullmatch(status["reason"])


# --- bad files into every per-run stage ----------------------------------------------------------

EXPECTED = {  # kind -> what its one error line says
    "corrupt": "corrupt",
    "cut in its header": "truncated (no footer) and nothing of a troop run survives",
    "cut before its first chunk": "truncated before the first step",
    "empty": "empty file",
    "foreign": "not an MCAP file",
}


@pytest.fixture
def bad_files(tmp_path: Path) -> dict[str, Path]:
    """A log of 2500 steps (chunks of 1000 steps) made bad in every way, and cut at two thirds
    (salvaged: its first two chunks are intact)."""
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[19.0, 19.0]]), NO_OBSTACLES)
    poses = np.linspace([0.0, 0.0], [9.0, 9.0], 2500)[:, None, :]
    data = (write_log(tmp_path / "good", scenario, poses) / "run.mcap").read_bytes()
    files = {
        "corrupt": data[:200] + bytes(b ^ 0x5A for b in data[200:-200]) + data[-200:],
        "cut in its header": data[:40],
        "cut before its first chunk": data[: first_chunk_offset(data) + 100],
        "empty": b"",
        "foreign": b"hello, not a log",
        "cut at two thirds": data[: 2 * len(data) // 3],
    }
    paths = {}
    for kind, content in files.items():
        path = tmp_path / "bad" / kind.replace(" ", "_") / "run.mcap"
        path.parent.mkdir(parents=True)
        path.write_bytes(content)
        paths[kind] = path
    return paths


@pytest.mark.parametrize("stage", ["read", "metrics", "figures", "recover"])
def test_bad_files_give_one_line_each_never_a_traceback(
    stage: str, cli: Cli, bad_files: dict[str, Path]
) -> None:
    result = cli.stage(stage, *bad_files.values())
    assert "Traceback" not in output(result)
    assert result.returncode == 1
    errors = result.stderr.splitlines()
    for kind, path in bad_files.items():
        said = [line for line in errors if str(path) in line]
        if kind == "cut at two thirds":  # salvaged: a result, no error
            assert said == [], said
            (line,) = [line for line in result.stdout.splitlines() if str(path.parent) in line]
            if stage != "figures":
                assert "truncated at step 1999 (salvaged 1999 steps)" in line, line
            continue
        assert len(said) == 1, (kind, result.stderr)
        assert said[0].startswith(f"pipelines.{stage}: error: "), said[0]
        assert EXPECTED[kind] in said[0].replace(str(path), "FILE"), (kind, said[0])


def test_a_log_finished_before_its_first_pose_is_reported_incomplete(cli: Cli) -> None:
    """A signal held while the recorders start is delivered before the first pose: the log is
    finished, marked incomplete, and holds no step. Every stage says so in one line."""
    folder = cli.cwd / "early"
    folder.mkdir()
    scenario = hand_scenario(np.array([[0.0, 0.0]]), np.array([[3.0, 0.0]]), NO_OBSTACLES)
    recorder = McapRecorder(folder / "run.mcap")
    recorder.start(hand_header(scenario, CONFIG, 8))
    recorder.close(RunOutcome(complete=False, steps=0, reason="SIGTERM"))
    said = "incomplete: interrupted before the first step (SIGTERM)"
    for stage in ("read", "metrics"):
        result = cli.stage(stage, folder)
        assert result.returncode == 1, output(result)
        (line,) = result.stderr.splitlines()
        assert line.startswith(f"pipelines.{stage}: error: ") and said in line, line
        assert "not a troop run log" not in line
    table = cli.stage("aggregate", folder)
    assert table.returncode == 0, output(table)
    assert f"  incomplete: {folder}: {folder / 'run.mcap'}: {said}" in table.stdout, table.stdout
