"""The aggregate's YAML reader: block by block, the same values as yaml.load gives for any
document (and the same errors), each block parsed once."""

from __future__ import annotations

from typing import Any

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from pipelines import yaml_blocks
from pipelines.yaml_blocks import LOADER, load

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=False),
    st.text(max_size=100),  # quotes, colons, line breaks, unicode, lines long enough to fold
)
keys = st.one_of(st.sampled_from(["a", "b", "job", "on", "x y", "1", "null"]), st.text(max_size=6))
documents = st.recursive(
    st.one_of(scalars, st.lists(scalars, max_size=3)),
    lambda inner: st.dictionaries(keys, inner, max_size=4) | st.lists(inner, max_size=3),
    max_leaves=20,
)


def whole(data: bytes) -> Any:
    return yaml.load(data, Loader=LOADER)


@given(documents, st.booleans())
def test_any_dumped_document_reads_as_yaml_load_reads_it(document: Any, unicode: bool) -> None:
    for style in (False, None):  # block style (Hydra's), PyYAML's default
        text = yaml.safe_dump(
            document, default_flow_style=style, allow_unicode=unicode, sort_keys=False
        )
        assert same(load(text.encode()), whole(text.encode()))


@pytest.mark.parametrize(
    "text",
    [
        "a: 1\n# a comment at column 0\nb: 2\n",
        "a: &x {k: 1}\nb: *x\n",  # an alias to another block's anchor
        "a: 1\n---\nb: 2\n",  # two documents: yaml.load's error
        'a: "one\ntwo"\nb: 2\n',  # a quoted scalar going on at column 0
        "a: [1,\n2]\nb: 3\n",  # a flow sequence going on at column 0
        "a: plain\nwords: go on\n",
        "a: 1\na: 2\n",  # a key twice: the last value, at the first place
        "hydra:\n  x: 1\n  x: 2\n  y:\n    - 1\n",
        "hydra:\n  run:\n    dir: a\n  # a comment\n  sweep: b\n",
        "hydra:\n   odd: 3\n  even: 2\n",  # bad indentation: yaml.load's error
        "hydra:\n  a: 1\nb: [\n",
        "- 1\n- 2\n",
        "plain text\n",
        "",
        "\ufeffa: 1\n",
        "a:\n\tb: 1\n",  # a tab: yaml.load's error
        "a: |\n  literal\n  text\nb: >\n  folded\n",
        "? complex\n: key\n",
        "'quoted': 1\n\"double\": 2\n",
        "a: 1\r\nb:\r\n  c: 2\r\n",
        "a: b: c\n",
        "b: 2\n<<: {b: 1}\n",  # a merge key after the key it merges: its place matters
        "h:\n  a: 1\n  <<: {a: 2}\n",
        "a: 1\n<<: {c: 3}\n",  # the merged key first
        "a: 1\n--- {b: 2}\n",  # a second document on the marker's line
        "a: 1\n--- !!map {b: 2}\n",
        "a: !!bool x\nb: [\n",  # a piece the loader cannot construct, then a syntax error
        "a: !!int ''\n---\nb: 1\n",
        "a: !!bool x\n",  # not YAML's error: the loader's own (KeyError)
    ],
)
def test_documents_that_are_not_plain_blocks_read_as_yaml_load_reads_them(text: str) -> None:
    data = text.encode()
    try:
        expected = whole(data)
    except Exception as error:
        with pytest.raises(type(error)):
            load(data)
        return
    assert same(load(data), expected)


def same(a: Any, b: Any) -> bool:
    """Equal, keys in the same order too."""
    return bool(a == b) and repr(a) == repr(b)


def test_bytes_that_are_not_utf8_read_as_yaml_load_reads_them() -> None:
    data = "a: é\n".encode("utf-16")
    assert load(data) == whole(data) == {"a": "é"}
    with pytest.raises(yaml.YAMLError):
        load(b"a: \xff\xfe\xfa\n")


def test_a_block_seen_before_is_not_parsed_again(monkeypatch: pytest.MonkeyPatch) -> None:
    first = b"hydra:\n  help: shared\n  job:\n    num: 1\n  runtime:\n    dir: /a\nseed: 1\n"
    second = b"hydra:\n  help: shared\n  job:\n    num: 2\n  runtime:\n    dir: /b\nseed: 2\n"
    a = load(first)
    parsed: list[str] = []
    real = yaml.load

    def counted(text: Any, Loader: Any) -> Any:
        parsed.append(text)
        return real(text, Loader=Loader)

    monkeypatch.setattr(yaml_blocks.yaml, "load", counted)
    b = load(second)
    assert parsed == [
        "hydra:\n  job:\n    num: 2\n",
        "hydra:\n  runtime:\n    dir: /b\n",
        "seed: 2\n",
    ]  # the blocks this job alone has
    monkeypatch.undo()
    assert a == whole(first) and b == whole(second)


mappings = st.recursive(
    st.dictionaries(keys, documents, min_size=1, max_size=4),
    lambda inner: st.dictionaries(keys, inner | documents, min_size=1, max_size=4),
    max_leaves=16,
)


@given(mappings, st.data())
def test_jobs_that_share_blocks_read_as_yaml_load_reads_them(first: Any, data: Any) -> None:
    """A document and another one leaf apart (a sweep's jobs): the second reads the first's
    blocks from the cache and its own anew."""
    path = data.draw(st.lists(st.integers(0, 3), min_size=1, max_size=3))
    second = changed(first, path, data.draw(documents))
    for document in (first, second):
        text = yaml.safe_dump(document, default_flow_style=False, sort_keys=False).encode()
        assert same(load(text), whole(text))


def changed(node: Any, path: list[int], value: Any) -> Any:
    """`node` with the value at `path` (key positions, as far as mappings go) replaced."""
    if not isinstance(node, dict) or not node or not path:
        return value
    key = list(node)[path[0] % len(node)]
    return {**node, key: changed(node[key], path[1:], value)}


def test_a_piece_one_level_down_is_not_taken_for_a_whole_block() -> None:
    """The first document's piece `a:` + `  b: null` is {b: None} one level down; the second
    document's whole block has the same text and is {a: {b: None}}."""
    assert load(b"a:\n  b: null\n  c: 1\n") == {"a": {"b": None, "c": 1}}
    assert load(b"a:\n  b: null\n") == {"a": {"b": None}}
