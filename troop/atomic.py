"""Writing result files so that a reader never sees half a file, and fingerprinting them.

A leaf (standard library only): the app and the pipelines both write through it.

`write_atomically` writes a temporary file of a unique name in the target's own folder (so two
writers of the same file never share it), flushes it to the disk, renames it over the target in
one step and flushes the folder. Until the rename the target is the old file (or none); after
it, the whole new one. If the write fails or is interrupted (KeyboardInterrupt included), the
temporary file is removed and the target is left as it was.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple


class Digest(NamedTuple):
    """A file's content fingerprint: the sha256 of its bytes (hex) and their number."""

    sha256: str
    size: int


def file_digest(path: Path) -> Digest:
    """The sha256 and size of the file at `path` (read in chunks). Raises OSError."""
    digest, size = hashlib.sha256(), 0
    with path.open("rb") as file:
        while chunk := file.read(1 << 20):
            digest.update(chunk)
            size += len(chunk)
    return Digest(digest.hexdigest(), size)


def temporary_beside(path: Path) -> Path:
    """Create an empty file of a new, unique name in `path`'s folder (`.NAME.RANDOM.part`)."""
    while True:
        partial = path.with_name(f".{path.name}.{secrets.token_hex(6)}.part")
        try:
            partial.open("xb").close()
        except FileExistsError:
            continue
        return partial


def write_atomically(path: Path, write: Callable[[Path], Any], replace: bool = True) -> None:
    """`write` a temporary file beside `path`, then move it into place in one step.

    `write` is handed the temporary file's path (created empty; it may open and overwrite it).
    With replace=False an existing `path` is never replaced: FileExistsError, nothing changed.
    """
    partial = temporary_beside(path)
    try:
        write(partial)
        fd = os.open(partial, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        if replace:
            os.replace(partial, path)
        else:
            put_new(partial, path)
    finally:
        partial.unlink(missing_ok=True)  # gone already after a rename
    sync_folder(path.parent)


def put_new(partial: Path, path: Path) -> None:
    """Put `partial` in place as `path`, which must not exist: a hard link (which fails if
    `path` exists), or where the file system has none, a rename after checking."""
    try:
        os.link(partial, path)
    except FileExistsError:
        raise
    except OSError:  # no hard links here (some network and FUSE file systems)
        if path.exists():
            raise FileExistsError(path) from None
        os.rename(partial, path)


def sync_folder(folder: Path) -> None:
    """Flush a folder's entries (a rename) to the disk, where the file system allows it."""
    with contextlib.suppress(OSError):  # some file systems refuse to fsync a folder
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_json(path: Path, data: dict[str, Any]) -> None:
    write_atomically(path, lambda p: p.write_text(json.dumps(data, indent=2)))
