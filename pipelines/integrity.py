"""Is a run folder still what its run wrote? `run.json`'s digests against the files on disk.

A run writes `run.json` last (troop.log_contract: DONE_FILE) with the sha256 and size of every
output it wrote (`digest_entries`). A listed file whose bytes differ (changed, truncated) or
that is gone is no longer the run's output: resume redoes such a job (troop.app.sweep), the
aggregate lists a run whose log differs as failed (pipelines.aggregate), and metrics.json is
recomputed when it differs (pipelines.metrics). A run.json that cannot be read, or one without
digests (written by an older troop: outputs listed by name only), verifies nothing.

Standard library and troop's two leaves only: the app imports it too.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from troop.atomic import Digest, file_digest
from troop.log_contract import DONE_CONFIG, DONE_FILE, DONE_OUTPUTS, RUN_OUTPUTS, SHA256, SIZE

Entry = dict[str, Any]  # {SHA256: hex digest, SIZE: bytes}: one file's digest as JSON


def as_entry(digest: Digest) -> Entry:
    """A digest as run.json and metrics.json record it."""
    return {SHA256: digest.sha256, SIZE: digest.size}


def digest_entry(path: Path) -> Entry:
    """The digest of the file at `path`, as run.json and metrics.json record it."""
    return as_entry(file_digest(path))


def digest_entries(folder: Path, names: Iterable[str]) -> dict[str, Entry]:
    return {name: digest_entry(folder / name) for name in names}


def is_entry(entry: Any) -> bool:
    size = entry.get(SIZE) if isinstance(entry, dict) else None
    return (
        isinstance(entry, dict)
        and isinstance(entry.get(SHA256), str)
        and isinstance(size, int)
        and not isinstance(size, bool)
    )


@dataclass(frozen=True)
class Recorded:
    """What a folder's run.json says. `outputs` is None when nothing can be verified (no
    run.json, an unreadable one, or one without digests); `problem` then says why."""

    exists: bool
    config_digest: str | None
    outputs: dict[str, Entry] | None
    problem: str


def read_recorded(folder: Path) -> Recorded:
    """The folder's run.json, read without trusting it: never raises on a bad file."""
    try:
        data = json.loads((folder / DONE_FILE).read_bytes())
    except FileNotFoundError:
        return Recorded(False, None, None, f"no {DONE_FILE}: the run did not finish")
    except (OSError, ValueError, RecursionError) as error:
        return Recorded(True, None, None, f"{DONE_FILE} is unreadable ({error})")
    if not isinstance(data, dict):
        return Recorded(True, None, None, f"{DONE_FILE} is not a JSON object")
    config = data.get(DONE_CONFIG)
    config = config if isinstance(config, str) else None
    outputs = data.get(DONE_OUTPUTS)
    if isinstance(outputs, list):
        return Recorded(True, config, None, f"{DONE_FILE} has no digests (an older troop's)")
    if (
        not isinstance(outputs, dict)
        or not set(outputs) <= set(RUN_OUTPUTS)  # never a path outside the run's own files
        or not all(is_entry(entry) for entry in outputs.values())
    ):
        return Recorded(True, config, None, f"{DONE_FILE} has no valid digests of its outputs")
    return Recorded(True, config, outputs, "")


def mismatch(path: Path, entry: Entry, found: Digest | None = None) -> str | None:
    """Why the file at `path` is not the one `entry` describes, or None when it is (`found`:
    its digest, if already computed)."""
    if found is None:
        if not path.is_file():
            return f"missing, though {DONE_FILE} lists it"
        try:
            found = file_digest(path)
        except OSError as error:
            return f"unreadable ({error.strerror})"
    if found.size != entry[SIZE]:
        return (
            f"{found.size} bytes where {DONE_FILE} recorded {entry[SIZE]}: "
            "truncated or changed since the run finished"
        )
    if found.sha256 != entry[SHA256]:
        return f"changed since the run finished (its sha256 differs from {DONE_FILE}'s)"
    return None


def damaged(folder: Path, outputs: dict[str, Entry]) -> dict[str, str]:
    """Each output of `outputs` (read_recorded) that is not intact any more, with the reason."""
    found = {name: mismatch(folder / name, entry) for name, entry in sorted(outputs.items())}
    return {name: reason for name, reason in found.items() if reason is not None}


def unverified(folder: Path) -> str | None:
    """Why the run folder is not verified complete (None when every output run.json lists is
    intact): the first damaged output, or what is wrong with run.json."""
    recorded = read_recorded(folder)
    if recorded.outputs is None:
        return recorded.problem
    for name, reason in damaged(folder, recorded.outputs).items():
        return f"{name}: {reason}"
    return None
