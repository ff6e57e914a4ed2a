"""The atomic writer (troop.atomic, the leaf the app and the pipelines write every result through):
a unique temporary file beside the target, flushed, renamed in one step; on an error or Ctrl-C
in the write, no temporary file and no partial target; and the digest of a file."""

from __future__ import annotations

import hashlib
import os
import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from troop import atomic
from troop.atomic import file_digest, write_atomically, write_json


def half_then(error: BaseException) -> Callable[[Path], None]:
    """A write callback that writes half a file, then raises `error`."""

    def write(path: Path) -> None:
        path.write_text('{"half": ')
        raise error

    return write


@pytest.mark.parametrize("error", [ValueError("boom"), KeyboardInterrupt()])
@pytest.mark.parametrize("before", [None, '{"old": 1}'])
def test_an_error_in_the_write_leaves_no_temporary_file_and_no_partial_target(
    tmp_path: Path, error: BaseException, before: str | None
) -> None:
    target = tmp_path / "metrics.json"
    if before is not None:
        target.write_text(before)
    with pytest.raises(type(error)):
        write_atomically(target, half_then(error))
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ([] if before is None else ["metrics.json"])
    if before is not None:
        assert target.read_text() == before  # the earlier result, untouched


def test_the_temporary_file_is_unique_and_beside_the_target(tmp_path: Path) -> None:
    target = tmp_path / "runs.csv"
    seen: list[Path] = []

    def write(path: Path) -> None:
        assert path.exists() and path.parent == tmp_path and path != target
        seen.append(path)
        path.write_text(str(len(seen)))

    write_atomically(target, write)
    write_atomically(target, write)
    assert seen[0] != seen[1]
    assert target.read_text() == "2"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.csv"]


def test_two_writers_of_one_file_never_share_a_temporary_file(tmp_path: Path) -> None:
    """Two processes of a sweep write sweep.json at once: each whole file, never a mix."""
    target = tmp_path / "sweep.json"
    texts = ["a" * 200_000, "b" * 200_000]
    threads = [threading.Thread(target=write_json, args=(target, {"text": text})) for text in texts]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert target.read_text() in (f'{{\n  "text": "{text}"\n}}' for text in texts)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.json"]


def test_the_file_and_its_folder_are_flushed_to_the_disk(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    synced: list[str] = []
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        real_fsync(fd)

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    target = tmp_path / "run.json"
    write_json(target, {"a": 1})
    assert len(synced) == 2
    assert Path(synced[0]).parent == tmp_path and Path(synced[0]).name.endswith(".part")
    assert Path(synced[1]) == tmp_path  # the folder, after the rename


def test_the_target_gets_the_usual_permissions(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    os.umask(umask)
    write_json(tmp_path / "run.json", {})
    assert (tmp_path / "run.json").stat().st_mode & 0o777 == 0o666 & ~umask


def test_file_digest_is_the_sha256_and_size_of_the_bytes(tmp_path: Path) -> None:
    data = os.urandom(3 << 20) + b"tail"  # more than one read of 1 MiB
    (tmp_path / "f").write_bytes(data)
    assert file_digest(tmp_path / "f") == (hashlib.sha256(data).hexdigest(), len(data))


def test_without_replace_an_existing_file_is_never_replaced(tmp_path: Path) -> None:
    target = tmp_path / "run.recovered.mcap"
    target.write_bytes(b"earlier")
    with pytest.raises(FileExistsError):
        write_atomically(target, lambda p: p.write_bytes(b"new"), replace=False)
    assert target.read_bytes() == b"earlier"
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]  # no .part left


def test_without_replace_a_new_file_is_put_in_place_whole(tmp_path: Path) -> None:
    target = tmp_path / "new.bin"
    write_atomically(target, lambda p: p.write_bytes(b"x" * 1000), replace=False)
    assert target.read_bytes() == b"x" * 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]
