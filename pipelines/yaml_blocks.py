"""Reading many YAML documents that share most of their text (a sweep's `.hydra/*.yaml`): a
block mapping is parsed key block by key block, each block's text once.

A document whose every line at column 0 starts a `key:` block (its other lines indented) is the
mapping of those blocks, each parsed alone. A block whose body is itself such a mapping two
spaces in (Hydra's `hydra:` key, its `runtime:`) is cut the same way, down to DEPTH levels,
each piece parsed under the lines of the keys above it. A block is parsed once per distinct
text and its value shared: what `load` returns is not to be changed. A document or block that
does not parse this way (a comment, a directive or a document start at column 0, a merge key,
an alias to another block's anchor, a piece that is not one key or that raises, text that is
not UTF-8) is parsed whole, as yaml.load parses it.
"""

from __future__ import annotations

from typing import Any

import yaml

LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml if there
INDENT = "  "  # a nested block's indentation (PyYAML's and Hydra's)
DEPTH = 2  # levels of nested blocks cut
CACHED = 1 << 14  # pieces kept (a sweep's distinct pieces are far fewer)
WHOLE = ("<<", "---")  # a merge key (its place among the keys matters) or a document start

known: dict[tuple[int, str], dict[Any, Any]] = {}  # (depth, piece under its keys' lines) ->
# its key and value there (the same text is one key at depth 0, its inner key at depth 1)


def load(data: bytes) -> Any:
    """The YAML document in `data`, as yaml.load with the safe loader gives it; raises where
    that raises (yaml.YAMLError, ValueError)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = ""
    found = None if text.startswith("\ufeff") else mapping(text, 0, "")
    return yaml.load(data, Loader=LOADER) if found is None else found


def mapping(text: str, depth: int, heads: str) -> dict[Any, Any] | None:
    """The block mapping `text` at nesting `depth` (under `heads`, its keys' lines) from its
    key blocks, or None if it is not one."""
    blocks = cut(text, INDENT * depth)
    if blocks is None:
        return None
    found: dict[Any, Any] = {}
    for block in blocks:
        value = block_entry(block, depth, heads)
        if value is None:
            return None
        found.update(value)
    return found


def block_entry(block: str, depth: int, heads: str) -> dict[Any, Any] | None:
    """A key block's {key: value} at `depth`, once per text: from its own blocks one level in
    if it has them, else parsed under `heads`; None if it is not one key."""
    text = f"{heads}{block}"
    if (depth, text) in known:
        return known[depth, text]
    value = nested(block, depth, heads) if depth < DEPTH else None
    value = parsed_entry(text, depth) if value is None else value
    if value is not None and len(known) < CACHED:
        known[depth, text] = value
    return value


def cut(text: str, indent: str) -> list[str] | None:
    """`text` cut before each line that starts at `indent` (None unless the first one does, or
    when a piece is a merge key or a document start): a piece that is not one key there does not
    parse as one (`parsed_entry`)."""
    lines = text.splitlines(keepends=True)
    n = len(indent)
    starts = [
        i for i, line in enumerate(lines) if line.startswith(indent) and line[n : n + 1].strip()
    ]
    if not starts or starts[0] != 0:
        return None
    pieces = ["".join(lines[a:b]) for a, b in zip(starts, [*starts[1:], len(lines)], strict=True)]
    return None if any(p.startswith(WHOLE, n) for p in pieces) else pieces


def nested(block: str, depth: int, heads: str) -> dict[Any, Any] | None:
    """A block `key:` whose body is a block mapping one level in, from the body's blocks; None
    if it is not one."""
    head, _, body = block.partition("\n")
    if not head.endswith(":") or not body:
        return None
    key = block_entry(f"{head}\n", depth, heads)  # {key: None}
    inner = None if key is None else mapping(body, depth + 1, f"{heads}{head}\n")
    return None if key is None or inner is None else {next(iter(key)): inner}


def parsed_entry(text: str, depth: int) -> dict[Any, Any] | None:
    """The one key and value that `text` (a piece under its keys' lines) holds at `depth`;
    None if it holds anything else or does not parse."""
    try:
        value = yaml.load(text, Loader=LOADER)
    except Exception:  # the whole document's parse says what is wrong
        return None
    found = None
    for _ in range(depth + 1):
        if not isinstance(value, dict) or len(value) != 1:
            return None
        found, value = value, next(iter(value.values()))
    return found
