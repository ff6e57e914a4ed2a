"""The YAML text Hydra writes for a config (`.hydra/*.yaml`), and that text for many configs
that differ from one template only at a few paths (a seed group's jobs).

A block mapping's text is its keys' texts one after another: the template's text is cut once
into blocks, those off the paths kept as text, and a job's text re-dumps only the blocks on
them (each as a one-key document nested under its parents, their header lines dropped where the
block before already wrote them). Used only where the template's own blocks put together give
its full text, checked once; otherwise every text is a full dump.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import yaml
from omegaconf._utils import get_omega_conf_dumper

Path = tuple[Any, ...]  # keys from the document's root


class YamlDumper(yaml.CDumper):
    """OmegaConf's YAML dumper (its quoting of strings) on libyaml's emitter: the same text."""


YamlDumper.add_representer(str, get_omega_conf_dumper().str_representer)  # type: ignore[arg-type]


def yaml_text(container: Any) -> str:
    """`container` (a config's plain containers) as OmegaConf.to_yaml writes its config."""
    return yaml.dump(
        container, default_flow_style=False, allow_unicode=True, sort_keys=False, Dumper=YamlDumper
    )


class TemplateText:
    """The YAML text of configs that are `template` but for the values at `paths` (dotted keys,
    each present in the template: a config made with `troop.app.seed_jobs.patched`)."""

    def __init__(self, template: dict[str, Any], paths: Sequence[str]) -> None:
        changed = [tuple(path.split(".")) for path in paths]
        self.blocks = cut(template, (), changed)  # (parents, key, on a path) in text order
        self.written = [  # per block, its parents' header lines the block before wrote
            common_length(parents, self.blocks[i - 1][0] if i else ())
            for i, (parents, _, _) in enumerate(self.blocks)
        ]
        self.fixed = [
            None if moving else self.block(template, i)
            for i, (_, _, moving) in enumerate(self.blocks)
        ]
        present = all(found(template, path) for path in changed)
        self.exact = present and self.joined(template) == yaml_text(template)

    def text(self, config: dict[str, Any]) -> str:
        """`config`'s YAML text, as `yaml_text` gives it."""
        return self.joined(config) if self.exact else yaml_text(config)

    def joined(self, config: dict[str, Any]) -> str:
        """The template's fixed blocks and `config`'s blocks on the paths, in order."""
        return "".join(
            self.block(config, i) if fixed is None else fixed for i, fixed in enumerate(self.fixed)
        )

    def block(self, config: dict[str, Any], index: int) -> str:
        """The text of block `index` of `config`: its parents' header lines that the block
        before did not write, then its key and value."""
        parents, key, _ = self.blocks[index]
        node: Any = {key: value_at(config, (*parents, key))}
        for parent in reversed(parents):
            node = {parent: node}
        text = yaml_text(node)
        start = 0
        for _ in range(self.written[index]):  # one header line per parent already written
            start = text.index("\n", start) + 1
        return text[start:]


def cut(
    node: dict[Any, Any], parents: Path, changed: Sequence[Path]
) -> list[tuple[Path, Any, bool]]:
    """The blocks of the mapping `node` at `parents`: a key with no changed path below it is one
    block; a non-empty mapping with changed paths only below it is cut into its keys' blocks."""
    blocks: list[tuple[Path, Any, bool]] = []
    for key, value in node.items():
        path = (*parents, key)
        below = [c for c in changed if c[: len(path)] == path]
        if below and isinstance(value, dict) and value and all(len(c) > len(path) for c in below):
            blocks += cut(value, path, below)
        else:
            blocks.append((parents, key, bool(below)))
    return blocks


def common_length(a: Path, b: Path) -> int:
    """How many leading keys two paths share."""
    n = 0
    for x, y in zip(a, b, strict=False):
        if x != y:
            break
        n += 1
    return n


def found(config: Any, path: Path) -> bool:
    """Whether `path` leads to a value through mappings."""
    for key in path:
        if not isinstance(config, dict) or key not in config:
            return False
        config = config[key]
    return True


def value_at(config: dict[Any, Any], path: Path) -> Any:
    node: Any = config
    for key in path:
        node = node[key]
    return node
