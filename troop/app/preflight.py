"""Everything a single run checks before Hydra writes its folder, and every error as one line.

Hydra composes the config, then creates the run folder, its `.hydra/` and `run.log`, and only
then calls troop. `RunChecks.on_run_start` (a Hydra callback, `hydra.callbacks.checks` in
conf/config.yaml) runs before that: it checks the folder's path and prepares the run
(`troop.app.session.prepare`: config rules, memory estimate, scenario), so a refused run leaves
nothing behind, not even an empty folder. A sweep job is checked in the job (failed.json).

`one_line` turns Hydra's and OmegaConf's composition and parse errors and YAML syntax errors into
the one line `troop: error: ...` that names the key or the file (`troop.app.cli.entry`).
"""

from __future__ import annotations

import os
import re
import shutil
import sys
from pathlib import Path
from typing import Any, NoReturn

import yaml
from hydra._internal.utils import get_args_parser
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import (
    ConfigCompositionException,
    HydraException,
    MissingConfigException,
    OverrideParseException,
    SearchPathException,
)
from hydra.experimental.callback import Callback
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from troop.app.budget import check_memory
from troop.app.configs import load_config, task_config
from troop.errors import UserError

HYDRA_FILES = {".hydra", "run.log"}  # what Hydra writes into a run folder before troop runs


class RunChecks(Callback):
    """Check a single run completely before Hydra writes anything."""

    new_folder: Path | None = None  # the first folder of the run's path that Hydra will make

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        folder = Path(str(config.hydra.run.dir)).absolute()
        missing = [path for path in (folder, *folder.parents) if not path.exists()]
        RunChecks.new_folder = missing[-1] if missing else None
        try:
            check_folder(folder, "hydra.run.dir")
            task = task_config(config)
            check_memory(load_config(task))  # the config's rules first: numpy is not loaded yet
            from troop.app.session import prepare  # the scenario, the planner: numpy, scipy

            prepare(task, keep=True)
        except Exception as error:  # Hydra would turn an exception here into a warning
            message = one_line(error)
            if message is None:
                raise
            refuse(message)


def discard_refused(out_dir: Path) -> None:
    """A single run refused inside the task (a viewer that does not answer, say): remove the
    folder Hydra made for it, if it made it and it holds only Hydra's files."""
    made = RunChecks.new_folder
    out_dir = out_dir.absolute()
    if made is None or not (out_dir == made or made in out_dir.parents) or not out_dir.is_dir():
        return
    if not {path.name for path in out_dir.iterdir()} <= HYDRA_FILES:
        return
    shutil.rmtree(out_dir)
    for path in out_dir.parents:  # the empty folders above it, up to the first one made
        if made not in (path, *path.parents):
            break
        try:
            path.rmdir()
        except OSError:
            break


def refuse(message: str) -> NoReturn:
    """The one line of a refused input, status 2."""
    print(f"troop: error: {flat(message)}", file=sys.stderr)
    sys.exit(2)


def check_folder(folder: Path, key: str) -> None:
    """`folder` is, or can be made, a folder this process writes in."""
    for path in (folder, *folder.parents):
        if path.exists():
            if not path.is_dir():
                kind = "is a file" if path == folder else f"is inside {path}, a file"
                raise UserError(f"{key}: {folder} {kind}; expected a folder")
            if not os.access(path, os.W_OK | os.X_OK):
                raise UserError(f"{key}: cannot write in {path}; choose another folder")
            return


def one_line(error: BaseException) -> str | None:
    """`error` as one line naming the key or file, or None for an error that is not the user's
    input (a bug: its traceback is shown)."""
    if isinstance(error, UserError):
        return flat(str(error))
    syntax = next((e for e in chain(error) if isinstance(e, yaml.YAMLError)), None)
    if syntax is not None:
        return yaml_line(syntax)
    if isinstance(error, OverrideParseException):
        return override_line(error)
    if isinstance(error, SearchPathException):
        found = re.search(r"'([^']*)' not found", str(error))
        folder = found[1] if found else str(error)
        return f"--config-dir: no folder {folder}; expected a folder laid out like conf/"
    if isinstance(error, MissingConfigException):
        return missing_line(error)
    omegaconf = next((e for e in chain(error) if isinstance(e, OmegaConfBaseException)), None)
    if omegaconf is not None:
        return omegaconf_line(omegaconf, error)
    if isinstance(error, ConfigCompositionException | HydraException):
        return flat(str(error))
    return None


def chain(error: BaseException) -> list[BaseException]:
    """`error` and its causes."""
    found: list[BaseException] = []
    current: BaseException | None = error
    while current is not None and current not in found:
        found.append(current)
        current = current.__cause__ or current.__context__
    return found


def flat(text: str) -> str:
    """Several lines as one."""
    return "; ".join(line.strip() for line in text.strip().splitlines() if line.strip())


def yaml_line(error: yaml.YAMLError) -> str:
    mark = getattr(error, "problem_mark", None) or getattr(error, "context_mark", None)
    problem = getattr(error, "problem", None) or str(error)
    where = "a YAML file"
    if mark is not None:
        where = f"{mark.name}:{mark.line + 1}:{mark.column + 1}"
    return f"{where}: YAML syntax error: {flat(str(problem))}"


def override_line(error: OverrideParseException) -> str:
    text = re.sub(r"See https://\S+ for details", "", str(error))
    return f"override {error.override!r}: {flat(text)} (see the override grammar, --help)"


def missing_line(error: MissingConfigException) -> str:
    """`scenario=nope`: the group, the missing option and the ones there are."""
    message = str(error)
    found = re.search(r"Could not find '([^']*)'", message)
    missing = found[1] if found else (error.missing_cfg_file or "a config")
    options = re.findall(r"^\t(\S+)$", message.split("Config search path")[0], flags=re.M)
    group = missing.rpartition("/")[0]
    available = f" (available: {', '.join(options)})" if options else ""
    key = f"{group}: " if group else ""
    return f"{key}no config {missing!r}{available}"


def omegaconf_line(error: OmegaConfBaseException, outer: BaseException) -> str:
    """A value of the wrong type, a key the schema lacks: `key: what is wrong`."""
    key = getattr(error, "full_key", None) or ""
    reason = flat(str(error).split("\n    full_key:")[0])
    reason = re.sub(r"\s*full_key: .*$", "", reason)
    if isinstance(error, OmegaConfBaseException) and "not in struct" in reason:
        reason = "unknown key"
    elif re.match(r"Key '[^']*' not in '\w+'", reason):
        reason = f"unknown key ({reason})"
    where = re.match(r"In '([^']*)'", str(outer))
    source = f" (in {config_file(where[1])})" if where else ""
    override = re.match(r"Error merging override (.*)", str(outer))
    if override:
        source = f" (override {override[1]})"
    return f"{key or 'config'}: {reason}{source}"


def config_file(name: str) -> str:
    """A config's file when it is the user's (`--config-dir`), else its name in conf/."""
    args, _ = get_args_parser().parse_known_args(sys.argv[1:])
    if args.config_dir is not None:
        path = Path(args.config_dir).absolute() / f"{name}.yaml"
        if path.is_file():
            return str(path)
    return f"config {name!r}"


def check_arguments(argv: list[str]) -> None:
    """The command line as Hydra will read it: its options (Hydra's own parser, whose errors
    would print its usage) and its overrides (Hydra's grammar). Raises UserError."""
    parser = get_args_parser()

    def error(message: str) -> Any:
        raise UserError(f"{message} (see --help)")

    parser.error = error  # type: ignore[method-assign]
    args = parser.parse_args(argv)
    for override in OverridesParser.create().parse_overrides(args.overrides):
        if not override.key_or_group:
            raise UserError(f"override {override.input_line!r}: expected a key before '='")
