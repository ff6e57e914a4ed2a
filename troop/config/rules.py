"""Value rules for the config schema, and the walk that applies them after composition.

Types are OmegaConf's job (checked at composition); ranges, shapes and geometry are ours. A
dataclass field states its rules in its metadata (`field(metadata=rules(at_least(3)))`); a
dataclass with rules across its fields has a `check(key)` method. `validate` walks a config in
field order and raises `ConfigError` naming the first key whose value is not allowed.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Sequence
from typing import Any

from troop.errors import ConfigError

Rule = Callable[[Any, str], None]  # (value, its full key) -> None, or raise ConfigError

# Bounds that keep every stage far from overflow, in one place (the README's "Bounds"):
LIMIT = 1e6  # |coordinate|, every length, weight and time step: squares and sums stay < 1e14
SMALLEST_WIDTH = 1e-6  # Gaussian widths: 1 / width^2 stays finite, (distance / width)^2 < 1e25
COUNT_LIMIT = 2**31 - 1  # vehicles, directions, obstacles, steps: the log's 32-bit indices
SEED_LIMIT = 2**63 - 1  # seeds: an int64 in the aggregate's tables


def rules(*checks: Rule) -> dict[str, tuple[Rule, ...]]:
    """Field metadata carrying `checks`, applied by `validate` to the field's value."""
    return {"rules": checks}


def validate(config: Any, key: str = "") -> None:
    """Apply every field's rules, then the dataclass's own `check`, depth first in field order."""
    for spec in dataclasses.fields(config):
        value = getattr(config, spec.name)
        path = f"{key}.{spec.name}" if key else spec.name
        for rule in spec.metadata.get("rules", ()):
            rule(value, path)
        if dataclasses.is_dataclass(value):
            validate(value, path)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if dataclasses.is_dataclass(item):
                    validate(item, f"{path}[{i}]")
    check = getattr(config, "check", None)
    if check is not None:
        check(key)


def finite(value: float) -> bool:
    """A finite number (Python's ints are, however large: math.isfinite would overflow)."""
    return isinstance(value, int) or math.isfinite(value)


def at_least(low: float) -> Rule:
    def rule(value: float, key: str) -> None:
        if not (value >= low and finite(value)):
            raise ConfigError(key, f"a finite number >= {low}", value)

    return rule


def at_most(high: float) -> Rule:
    bound = f"{high}" if isinstance(high, int) else f"{high:g}"

    def rule(value: float, key: str) -> None:
        if not value <= high:
            raise ConfigError(key, f"<= {bound}", value)

    return rule


limited = at_most(LIMIT)  # lengths, weights, times: at most LIMIT
counted = at_most(COUNT_LIMIT)  # counts and indices: they fit the log's 32-bit fields


def positive(value: float, key: str) -> None:
    """A length, weight or time: finite, > 0 and <= LIMIT."""
    if not (value > 0 and finite(value)):
        raise ConfigError(key, "a finite number > 0", value)
    limited(value, key)


def nonnegative(value: float, key: str) -> None:
    """A length or weight that may be 0: finite, >= 0 and <= LIMIT."""
    at_least(0.0)(value, key)
    limited(value, key)


def gaussian_width(value: float, key: str) -> None:
    """A Gaussian width: SMALLEST_WIDTH <= value <= LIMIT."""
    at_least(SMALLEST_WIDTH)(value, key)
    limited(value, key)


def optional(rule: Rule) -> Rule:
    """`rule`, unless the value is None (null)."""

    def check(value: Any, key: str) -> None:
        if value is not None:
            rule(value, key)

    return check


def each(rule: Rule) -> Rule:
    """`rule` on every item of a list, keyed `key[i]`."""

    def check(values: Sequence[Any], key: str) -> None:
        for i, value in enumerate(values):
            rule(value, f"{key}[{i}]")

    return check


def ordered_range(low: float = 0.0, positive_high: bool = False) -> Rule:
    """[lo, hi] with low <= lo <= hi <= LIMIT, finite (and hi > 0 with `positive_high`)."""

    def rule(values: Sequence[float], key: str) -> None:
        numbers = all(finite(v) for v in values)
        if len(values) != 2 or not numbers or not low <= values[0] <= values[1]:
            raise ConfigError(key, f"[lo, hi] with {low} <= lo <= hi", list(values))
        limited(values[1], f"{key}[1]")
        if positive_high:
            positive(values[1], f"{key}[1]")

    return rule


def positive_low(values: Sequence[float], key: str) -> None:
    """[lo, hi] ordered with lo > 0."""
    ordered_range()(values, key)
    positive(values[0], f"{key}[0]")


def width_range(values: Sequence[float], key: str) -> None:
    """[lo, hi] ordered with lo >= SMALLEST_WIDTH: Gaussian widths."""
    ordered_range()(values, key)
    gaussian_width(values[0], f"{key}[0]")


def point(values: Sequence[float], key: str) -> None:
    """[x, y] or [x, y, z]: finite numbers with |x|, |y|, |z| <= LIMIT (which of the two the
    scenario's `dimensions` says: `ScenarioConfig.check`)."""
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    inside = numbers and all(finite(v) and abs(v) <= LIMIT for v in values)
    if len(values) not in (2, 3) or not inside:
        raise ConfigError(
            key, f"a point [x, y] or [x, y, z] of finite numbers within +-{LIMIT:g}", list(values)
        )


def one_of(*allowed: Any) -> Rule:
    def rule(value: Any, key: str) -> None:
        if value not in allowed:
            raise ConfigError(key, "one of " + ", ".join(map(str, allowed)), value)

    return rule


SAFE_NAME = re.compile(r"[A-Za-z0-9_.-]+")


def safe_name(value: str, key: str) -> None:
    """A name that becomes a folder name: letters, digits, `_`, `-` and `.`, no `..`, so that
    it is one folder, never a path outside the folder it is put in."""
    if not SAFE_NAME.fullmatch(value) or ".." in value or value == ".":
        raise ConfigError(
            key, "a name of letters, digits, '_', '-' and '.' (no '/' and no '..')", value
        )


def check_vehicle_indices(listed: Sequence[int], n_vehicles: int) -> None:
    """Listed cost vehicles must exist (known only once the scenario is built)."""
    for i, vehicle in enumerate(listed):
        if vehicle >= n_vehicles:
            raise ConfigError(
                f"record.costs.listed[{i}]", f"a vehicle index below {n_vehicles}", vehicle
            )
