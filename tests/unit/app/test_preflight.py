"""troop.app.preflight and the checks before a run: its folder's path, the run prepared once,
every composition and parse error as one line naming the key or the file."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hydra.errors import OverrideParseException, SearchPathException

from troop.app import session
from troop.app.configs import composed, load_config, resolved_config
from troop.app.preflight import check_arguments, check_folder, one_line
from troop.config.rules import SEED_LIMIT, at_least, at_most, point
from troop.errors import ConfigError, UserError


def test_a_run_checked_before_hydra_is_not_built_twice() -> None:
    cfg = composed("scenario.max_steps=5")
    kept = session.prepare(cfg, keep=True)
    assert session.prepare(cfg) is kept  # the run takes what the check built
    assert session.prepare(cfg) is not kept  # once only
    other = session.prepare(composed("seed=1"), keep=True)
    assert session.prepare(composed("seed=2")) is not other  # another config is built anew


def test_a_batch_job_takes_its_first_jobs_config_when_only_the_seed_differs() -> None:
    first = session.prepare(composed("scenario.max_steps=5"))
    same = resolved_config(composed("scenario.max_steps=5", "seed=7"))
    checked = session.reseeded(first, same)
    assert checked is not None and checked[1] is same
    assert checked[0] == load_config(composed("scenario.max_steps=5", "seed=7"))
    assert checked[0].scenario is first.config.scenario  # shared, not built again
    other = resolved_config(composed("scenario.max_steps=6", "seed=7"))
    assert session.reseeded(first, other) is None  # another config: built anew
    with pytest.raises(ConfigError, match=r"^seed"):
        session.reseeded(first, resolved_config(composed("scenario.max_steps=5", "seed=-1")))


def test_the_run_folder_must_be_a_folder_one_can_write(tmp_path: Path) -> None:
    check_folder(tmp_path / "new" / "run", "hydra.run.dir")  # made later, by Hydra
    (tmp_path / "file").write_text("")
    with pytest.raises(UserError, match=r"^hydra\.run\.dir: .*/file is a file"):
        check_folder(tmp_path / "file", "hydra.run.dir")
    with pytest.raises(UserError, match=r"^hydra\.run\.dir: .*/file/run is inside .*/file"):
        check_folder(tmp_path / "file" / "run", "hydra.run.dir")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--bogus"], r"^unrecognized arguments: --bogus"),
        (["=3"], r"^override '=3': expected a key"),
        (["+=3"], r"^override '\+=3': expected a key"),
    ],
)
def test_the_command_line_is_checked_first(argv: list[str], message: str) -> None:
    with pytest.raises(UserError, match=message):
        check_arguments(argv)


def test_a_good_command_line_passes() -> None:
    check_arguments(["-m", "--config-dir", "x", "seed=range(0,3)", "planner.n_directions=36"])


def test_hydra_and_yaml_errors_are_one_line() -> None:
    parse = OverrideParseException(override="seed=[", message="Error parsing\nmissing ']'")
    assert one_line(parse) == (
        "override 'seed=[': Error parsing; missing ']' (see the override grammar, --help)"
    )
    missing = SearchPathException("Additional config directory '/nowhere' not found")
    assert one_line(missing) == (
        "--config-dir: no folder /nowhere; expected a folder laid out like conf/"
    )
    with pytest.raises(yaml.YAMLError) as caught:
        yaml.safe_load("a: [1, 2\nb: 3\n")
    line = one_line(caught.value)
    assert line is not None and line.startswith("<unicode string>:2:") and "YAML" in line
    assert one_line(ValueError("a bug")) is None  # not the user's: its traceback is shown


def test_a_config_error_from_hydra_names_the_key() -> None:
    with pytest.raises(Exception) as caught:
        composed("planner.n_directions=many")
    assert one_line(caught.value) == (
        "planner.n_directions: Value 'many' of type 'str' could not be converted to Integer "
        "(override planner.n_directions=many)"
    )
    with pytest.raises(Exception) as caught:
        composed("planner.foo=1")
    line = one_line(caught.value)
    assert line is not None and line.startswith("planner.foo: unknown key")


def test_bounds_handle_any_number() -> None:
    at_least(0)(10**400, "seed")  # a huge int is finite (math.isfinite would overflow)
    with pytest.raises(ConfigError, match=r"^seed: expected <= 9223372036854775807, got 1180"):
        at_most(SEED_LIMIT)(2**70, "seed")
    with pytest.raises(ConfigError, match=r"within \+-1e\+06"):
        point([1e7, 0.0], "scenario.goals[0]")
