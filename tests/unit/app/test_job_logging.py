"""The batched launcher's job logging: a job's run.log gets what Hydra's configure_log would
give it, whether its file handler is moved there or the logging is configured anew."""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any, cast

import pytest
from hydra.core.utils import configure_log
from omegaconf import OmegaConf

from troop.app import batched_runs
from troop.app.batched_runs import BatchJob
from troop.app.seed_jobs import JobLogging, file_moves
from troop.app.session import OpenRun


def job_logging(folder: Path, form: str = "%(message)s") -> dict[str, Any]:
    """Hydra's default job logging, resolved for a job whose folder is `folder`."""
    return {
        "version": 1,
        "formatters": {"simple": {"format": form}},
        "handlers": {
            "console": {
                "class": "logging.StreamHandler",
                "formatter": "simple",
                "stream": "ext://sys.stdout",
            },
            "file": {
                "class": "logging.FileHandler",
                "formatter": "simple",
                "filename": str(folder / "run.log"),
            },
        },
        "root": {"level": "INFO", "handlers": ["console", "file"]},
        "disable_existing_loggers": False,
    }


@pytest.fixture(autouse=True)
def root_logger() -> Iterator[None]:
    """Put the root logger back as the test found it (configure_log replaces its handlers)."""
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    yield
    for handler in root.handlers:
        if handler not in handlers:
            handler.close()
    root.handlers[:], root.level = handlers, level


def folders(tmp_path: Path, n: int) -> list[Path]:
    made = [tmp_path / f"job{i}" for i in range(n)]
    for folder in made:
        folder.mkdir()
    return made


def handlers() -> list[logging.Handler]:
    return list(logging.getLogger().handlers)


def test_jobs_that_differ_in_their_file_move_its_handler(tmp_path: Path) -> None:
    a, b = folders(tmp_path, 2)
    jobs = JobLogging()
    jobs.configure(job_logging(a), False)
    logging.getLogger("troop.job").info("first of a")
    installed = handlers()
    jobs.configure(job_logging(b), False)
    assert all(x is y for x, y in zip(handlers(), installed, strict=True))  # moved, not new
    logging.getLogger("troop.job").info("b")
    jobs.configure(job_logging(a), False)
    logging.getLogger("troop.job").info("second of a")
    jobs.configure(job_logging(a), False)  # already there: nothing to move
    logging.getLogger().handlers[1].flush()
    assert (a / "run.log").read_text() == "first of a\nsecond of a\n"
    assert (b / "run.log").read_text() == "b\n"


def test_what_a_move_leaves_is_what_configure_log_writes(tmp_path: Path) -> None:
    moved, fresh = folders(tmp_path, 2)
    jobs = JobLogging()
    jobs.configure(job_logging(tmp_path), False)
    jobs.configure(job_logging(moved), False)
    logging.getLogger("troop").info("a line")
    logging.getLogger("troop").debug("below the level")
    configure_log(OmegaConf.create(job_logging(fresh)), False)
    logging.getLogger("troop").info("a line")
    logging.getLogger("troop").debug("below the level")
    logging.getLogger().handlers[1].flush()
    assert (moved / "run.log").read_bytes() == (fresh / "run.log").read_bytes() == b"a line\n"


def test_anything_else_configures_anew(tmp_path: Path) -> None:
    a, b, c, d = folders(tmp_path, 4)
    jobs = JobLogging()
    jobs.configure(job_logging(a), False)
    configure_log(None, False)  # type: ignore[arg-type]  # someone else's logging came between
    before = handlers()
    jobs.configure(job_logging(b), False)
    assert not any(x is y for x in handlers() for y in before)
    installed = handlers()
    jobs.configure(job_logging(c, "[%(levelname)s] %(message)s"), False)  # another format
    assert not any(x is y for x in handlers() for y in installed)
    logging.getLogger("troop").info("c")
    logging.getLogger().handlers[1].flush()
    assert (c / "run.log").read_text() == "[INFO] c\n"
    installed = handlers()
    jobs.configure(job_logging(d, "[%(levelname)s] %(message)s"), True)  # verbose now
    assert not any(x is y for x in handlers() for y in installed)


def test_only_file_names_of_file_handlers_are_moves(tmp_path: Path) -> None:
    a, b = job_logging(tmp_path / "a"), job_logging(tmp_path / "b")
    assert file_moves(a, b) == {"file": str(tmp_path / "b" / "run.log")}
    assert file_moves(a, a) == {}
    assert file_moves(a, {**b, "disable_existing_loggers": True}) is None  # would disable loggers
    assert file_moves(a, {**b, "root": {"level": "DEBUG", "handlers": ["file"]}}) is None
    rotating = {**b["handlers"]["file"], "class": "logging.handlers.RotatingFileHandler"}
    assert file_moves(a, {**b, "handlers": {**b["handlers"], "file": rotating}}) is None
    assert file_moves(a, {**b, "handlers": {"file": b["handlers"]["file"]}}) is None


def test_a_failing_job_closes_its_recorders_with_its_own_logging(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Job a ended (the logging points at a's run.log); job b's recorder write then fails:
    what b's recorders say on closing goes to b's run.log, not a's."""
    a, b = folders(tmp_path, 2)
    jobs = JobLogging()

    def log_here(folder: Path) -> Callable[[], None]:
        return lambda: jobs.configure(job_logging(folder), False)

    class Recording:
        def close(self, error: BaseException | None = None) -> None:
            logging.getLogger("troop").warning("the Rerun stream was not fully delivered")

    monkeypatch.setattr(batched_runs, "job_error", lambda out_dir, name, error: "failed")
    first = BatchJob({}, lambda: OmegaConf.create(), a, "a", log_here(a), lambda outcome: None)
    second = BatchJob({}, lambda: OmegaConf.create(), b, "b", log_here(b), lambda outcome: None)
    first.log_here()
    logging.getLogger("troop.job").info("a ended")
    second.current = cast(OpenRun, SimpleNamespace(recording=Recording()))
    second.fail(RuntimeError("a recorder's write failed"))
    logging.getLogger().handlers[1].flush()
    assert (a / "run.log").read_text() == "a ended\n"
    assert (b / "run.log").read_text() == "the Rerun stream was not fully delivered\n"


def test_a_file_handler_of_mode_w_truncates_a_jobs_run_log_once(tmp_path: Path) -> None:
    """With `mode: w`, a run.log left by an earlier attempt is truncated when the job starts;
    its lines at the start stay when the logging comes back to it at its end, moved there or
    configured anew."""
    a, b = folders(tmp_path, 2)
    (a / "run.log").write_text("an earlier attempt\n")
    writing = {}
    for folder in (a, b):
        values = job_logging(folder)
        values["handlers"]["file"]["mode"] = "w"
        writing[folder] = values
    jobs = JobLogging()
    for folder in (a, b):  # the jobs start
        jobs.configure(writing[folder], False)
        logging.getLogger("troop.job").info(f"redoing {folder.name}")
    jobs.configure(writing[a], False)  # a ends: moved back
    logging.getLogger("troop.job").info("a ended")
    configure_log(None, False)  # type: ignore[arg-type]  # the sweep's logging in between
    jobs.configure(writing[b], False)  # b ends: configured anew
    logging.getLogger("troop.job").info("b ended")
    logging.getLogger().handlers[1].flush()
    assert (a / "run.log").read_text() == f"redoing {a.name}\na ended\n"
    assert (b / "run.log").read_text() == f"redoing {b.name}\nb ended\n"
