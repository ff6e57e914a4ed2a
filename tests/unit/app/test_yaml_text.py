"""A seed group's .hydra/*.yaml texts from the template's blocks: the same text as a full
dump for any values at the paths, and a full dump where the blocks would not give it."""

from __future__ import annotations

from typing import Any, cast

from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from hypothesis import given
from hypothesis import strategies as st
from omegaconf import OmegaConf

from troop.app.configs import compose_config
from troop.app.seed_jobs import patched
from troop.app.yaml_text import TemplateText, found, value_at, yaml_text

JOB_PATHS = [
    "hydra.overrides.task",
    "hydra.job.override_dirname",
    "hydra.job.id",
    "hydra.job.num",
    "hydra.runtime.output_dir",
]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=False),
    st.text(max_size=120),  # quoting, line breaks, unicode, long lines
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=8,
)
keys = st.sampled_from(["a", "b", "job", "seed", "on", "x y", "1"])
documents = st.recursive(
    st.dictionaries(keys, values, min_size=1, max_size=4),
    lambda inner: st.dictionaries(keys, st.one_of(values, inner), min_size=1, max_size=4),
    max_leaves=12,
)


def leaf_paths(node: dict[str, Any], parents: tuple[str, ...] = ()) -> list[str]:
    """Every dotted path of `node` (mappings and their leaves)."""
    found = []
    for key, value in node.items():
        path = (*parents, key)
        found.append(".".join(path))
        if isinstance(value, dict):
            found += leaf_paths(value, path)
    return found


def hydra_section() -> dict[str, Any]:
    """A real composed config's Hydra section, as .hydra/hydra.yaml holds it."""
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(version_base="1.3", config_module="troop.conf"):
            config = compose("config", overrides=["seed=3"], return_hydra_config=True)
    finally:
        GlobalHydra.instance().clear()
    hydra = OmegaConf.to_container(config.hydra, enum_to_str=True)
    assert isinstance(hydra, dict)
    return {"hydra": hydra}


def test_a_jobs_hydra_yaml_from_the_template_is_its_full_dump() -> None:
    template = hydra_section()
    text = TemplateText(template, JOB_PATHS)
    assert text.exact and sum(moving for *_, moving in text.blocks) == len(JOB_PATHS)
    jobs = [
        (["seed=7", "scenario=two_groups"], "scenario=two_groups,seed=7", "7", 7, "/runs/a"),
        (["seed=123456789012345678901234567890"], "x" * 300, "12", 12, "/runs/" + "a b " * 40),
        ([], "", "0", 0, "'quoted': yes, {flow}"),
    ]
    for job in jobs:
        config = patched(template, dict(zip(JOB_PATHS, job, strict=True)))
        assert text.text(config) == yaml_text(config)
    assert yaml_text(template).startswith("hydra:\n")


def test_a_jobs_config_yaml_from_the_template_is_its_full_dump() -> None:
    task = cast(
        dict[str, Any],
        OmegaConf.to_container(OmegaConf.structured(compose_config()), enum_to_str=True),
    )
    text = TemplateText(task, ["seed"])
    assert text.exact
    for seed in (0, 5, -1, 2**70, "text: with a colon", None, [1, 2]):
        assert text.text({**task, "seed": seed}) == yaml_text({**task, "seed": seed})


@given(documents, st.data())
def test_any_values_at_any_paths_give_the_full_dump(document: dict[str, Any], data: Any) -> None:
    paths = data.draw(st.lists(st.sampled_from(leaf_paths(document)), min_size=1, max_size=3))
    text = TemplateText(document, paths)
    new = data.draw(st.lists(values, min_size=len(paths), max_size=len(paths)))
    config = document
    for path, value in zip(paths, new, strict=True):  # in turn: one path may be below another
        parent = tuple(path.split(".")[:-1])
        if found(config, parent) and isinstance(value_at(config, parent), dict):
            config = patched(config, {path: value})
    assert text.text(config) == yaml_text(config)


def test_a_template_whose_blocks_do_not_give_its_text_dumps_in_full() -> None:
    long_key = "k" * 200  # a key past 128 characters is a complex key ("? ..."): two lines
    template = {long_key: {"a": 1, "b": 2}, "c": 3}
    text = TemplateText(template, [f"{long_key}.a"])
    config = patched(template, {f"{long_key}.a": 5})
    assert not text.exact and text.text(config) == yaml_text(config)
    missing = TemplateText({"a": 1}, ["b"])  # a path not in the template: full dumps
    assert not missing.exact and missing.text({"a": 1, "b": 2}) == yaml_text({"a": 1, "b": 2})
