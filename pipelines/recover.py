"""Recover a log cut short: a valid MCAP file of what survives of it, as `mcap recover` does.

    python -m pipelines.recover RUN [RUN ...]     # RUN/run.mcap -> RUN/run.recovered.mcap
    python -m pipelines.recover RUN.mcap --out FILE.mcap

A run killed by SIGKILL or a power cut (or a full disk) leaves a `run.mcap` without its footer.
Its records up to the last intact chunk (`pipelines.read.salvage`) are written again into a
finished file with its summary and indexes, and a `troop.status` record: incomplete,
`truncated at step K (salvaged K steps)`. A finished log with a corrupt chunk is recovered up to
that chunk the same way (`corrupt after step K`). A finished, readable log needs nothing: the
stage says so and writes nothing. The output never replaces a file: not run.mcap, not an
earlier recovery.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import IO

from mcap.writer import CompressionType, IndexType, Writer

from pipelines.read import LogError, Salvage, each_run, finished, read_run, salvage
from troop.atomic import write_atomically
from troop.log_contract import INCOMPLETE, LOG_FILE, STATUS
from troop.log_contract import RECOVERED_FILE as RECOVERED


def log_path(path: Path) -> Path:
    return path / LOG_FILE if path.is_dir() else path


def recover(path: Path, out: Path | None = None) -> str:
    """Write what survives of the log at `path` (run folder or .mcap) to `out` (default: beside
    it, run.recovered.mcap); returns the stage's line. Raises LogError."""
    log = log_path(path)
    if not log.is_file():
        raise LogError(f"{log}: no such file")
    out = out or log.with_name(RECOVERED)
    if out.resolve() == log.resolve():
        raise LogError(f"{out}: the output would replace the log itself; choose another --out")
    if finished(log):
        try:
            intact = read_run(log)
        except LogError:
            intact = None  # a finished file with a corrupt chunk: recovered up to it
        if intact is not None:
            return f"{log}: finished and readable ({intact.status}): nothing to recover"
        kind = "corrupt after"
    else:
        kind = "truncated at"
    if out.exists():
        raise LogError(f"{out} exists already; remove it or choose another --out")
    if not out.parent.is_dir():
        raise LogError(f"{out.parent}: no such folder")
    found = salvage(log)
    steps = found.poses() - 1
    if steps < 0:
        raise LogError(f"{log}: {kind.split()[0]} before the first step: nothing to recover")
    reason = f"{kind} step {steps} (salvaged {steps} steps)"
    write_new(out, lambda file: write_salvage(file, found, steps, reason))
    return f"{log}: {reason}; wrote {out}"


def write_salvage(file: IO[bytes], found: Salvage, steps: int, reason: str) -> None:
    """The salvaged records as a finished MCAP file, as troop's recorder writes one (zstd
    chunks, every index but attachments), its status last."""
    writer = Writer(
        file,
        compression=CompressionType.ZSTD,
        index_types=IndexType.ALL & ~IndexType.ATTACHMENT,
    )
    writer.start(profile="", library="troop pipelines.recover")
    schemas = {
        old: writer.register_schema(s.name, s.encoding, s.data) for old, s in found.schemas.items()
    }
    channels = {
        old: writer.register_channel(
            c.topic, c.message_encoding, schemas.get(c.schema_id, 0), dict(c.metadata)
        )
        for old, c in found.channels.items()
    }
    for record in found.metadata:
        if record.name != STATUS:
            writer.add_metadata(record.name, dict(record.metadata))
    for message in found.messages():
        if message.channel_id in channels:
            writer.add_message(
                channels[message.channel_id],
                log_time=message.log_time,
                data=message.data,
                publish_time=message.publish_time,
                sequence=message.sequence,
            )
    status = {
        "status": json.dumps(INCOMPLETE),
        "steps": json.dumps(steps),
        "reason": json.dumps(reason),
    }
    writer.add_metadata(STATUS, status)
    writer.finish()


def write_new(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    """Write `path` whole or not at all, never replacing a file that is there."""

    def write_file(partial: Path) -> None:
        with partial.open("wb") as file:
            write(file)

    try:
        write_atomically(path, write_file, replace=False)
    except FileExistsError:
        raise LogError(f"{path} exists already; remove it or choose another --out") from None
    except OSError as error:
        raise LogError(f"{path}: cannot write it ({error.strerror or error})") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.recover",
        description="Write a valid MCAP file (run.recovered.mcap beside it) of what survives of "
        "a run.mcap cut short, marked incomplete.",
    )
    parser.add_argument("paths", nargs="+", type=Path, help="run folders or run.mcap files")
    parser.add_argument("--out", type=Path, help="the recovered file (one path only)")
    args = parser.parse_args(argv)
    if args.out is not None and len(args.paths) > 1:
        parser.error("--out goes with one path")
    return each_run("recover", args.paths, lambda path: recover(path, args.out))


if __name__ == "__main__":
    sys.exit(main())
