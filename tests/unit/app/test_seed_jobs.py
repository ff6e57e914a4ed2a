"""The batched launcher's pieces that stand in for per-job copies of the config: the template's
patching, the checks that send a group down the composed path, and the batch's tallies of
worlds that record nothing."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.experimental.callback import Callback
from omegaconf import OmegaConf

from troop.app import batched
from troop.app.batched import parsed_overrides
from troop.app.batched_runs import Tallies
from troop.app.configs import compose_config
from troop.app.seed_jobs import assigned, interpolated, patched, watched
from troop.core.loop import RunTally
from troop.core.planners import make_planner
from troop.core.planners.contour import ContourPlanner
from troop.core.scenario import build_scenario
from troop.core.seeding import stream
from troop.core.worlds import simulate_worlds


def test_patched_copies_the_dicts_along_its_paths_and_shares_the_rest() -> None:
    shared = {"x": [1, 2]}
    base: dict[str, Any] = {"hydra": {"job": {"id": "0", "num": 0}, "other": shared}, "seed": 1}
    out = patched(base, {"hydra.job.id": "7", "hydra.job.num": 7, "seed": 5})
    assert out == {"hydra": {"job": {"id": "7", "num": 7}, "other": shared}, "seed": 5}
    assert base == {"hydra": {"job": {"id": "0", "num": 0}, "other": shared}, "seed": 1}
    assert out["hydra"]["other"] is shared and out["hydra"] is not base["hydra"]
    assert list(out["hydra"]["job"]) == ["id", "num"]  # the keys keep their order


def test_interpolated_finds_an_interpolation_at_any_depth() -> None:
    assert not interpolated({"a": 1, "b": ["x", {"c": "plain $ text"}], "d": None})
    assert interpolated({"a": {"b": [1, "${seed}"]}})
    assert interpolated({"a": "runs/${now:%H}"})


def test_assigned_sets_the_leaves_that_differ_and_refuses_other_keys() -> None:
    node = OmegaConf.create({"handlers": {"file": {"filename": "a/run.log"}}, "root": {"x": 1}})
    assert assigned(node, {"handlers": {"file": {"filename": "b/run.log"}}, "root": {"x": 1}})
    assert node.handlers.file.filename == "b/run.log"
    assert not assigned(node, {"handlers": {"file": {"filename": "c"}}, "root": {"y": 1}})
    assert not assigned(node, {"handlers": {"file": "c"}, "root": {"x": 1}})  # a dict no more
    assert not assigned(node, {"handlers": {"file": {"filename": "d"}}})


class WatchesJobs(Callback):
    def on_job_end(self, config: Any, job_return: Any, **kwargs: Any) -> None:
        pass


class WatchesTheSweep(Callback):
    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        pass


class Callbacks:
    def __init__(self, *callbacks: Callback) -> None:
        self.callbacks = list(callbacks)


def test_a_callback_that_watches_jobs_is_seen() -> None:
    assert not watched(Callbacks(WatchesTheSweep(), Callback()))
    assert watched(Callbacks(WatchesTheSweep(), WatchesJobs()))


def test_the_batch_tallies_add_up_to_what_each_worlds_records_do() -> None:
    """Worlds that end at different poses (seeds 0, 1, 4 arrive in 183 to 212 steps)."""
    config = compose_config("scenario=two_groups", "scenario.max_steps=215")
    seeds = [0, 1, 4, 5]
    scenarios = [build_scenario(config.scenario, seed) for seed in seeds]
    planner = make_planner(config.planner, scenarios[0])
    assert isinstance(planner, ContourPlanner)
    rngs = [stream(replace(config, seed=s).seed, "perturbation") for s in seeds]
    summed = [RunTally() for _ in seeds]
    tallies, made = Tallies(len(seeds)), {}
    for pose in simulate_worlds(scenarios, planner, rngs):
        tallies.add(pose)
        for w, step in pose.records():
            summed[w].add(step)
        made.update({w: tallies.tally(w, step) for w, step in pose.ended})
    assert sorted(made) == [0, 1, 2, 3]
    assert len({t.steps for t in summed}) > 1  # they did end apart
    for w, tally in made.items():
        assert tally.steps == summed[w].steps
        assert repr(tally.min_separation) == repr(summed[w].min_separation)
        assert tally.planner_seconds == summed[w].planner_seconds
        assert tally.last is summed[w].last


def test_a_seed_variant_of_a_parsed_job_gets_what_the_parser_gives(monkeypatch: Any) -> None:
    parse = OverridesParser.create().parse_overrides
    first = ("scenario=two_groups", "seed=7", "planner.w_goal=2")
    parsed_overrides(first)
    parses: list[list[str]] = []
    real = OverridesParser.create

    def counted() -> OverridesParser:
        parser = real()
        original = parser.parse_overrides
        parser.parse_overrides = lambda lines: parses.append(lines) or original(lines)  # type: ignore[method-assign]
        return parser

    monkeypatch.setattr(batched.OverridesParser, "create", counted)
    for seed in ("seed=0", "seed=8", "seed=123456789012345678901234567890"):
        job = ("scenario=two_groups", seed, "planner.w_goal=2")
        assert list(parsed_overrides(job)) == parse(list(job))
    assert parses == []  # none of them parsed
    others = [
        ("scenario=two_groups", "seed=07", "planner.w_goal=2"),  # not a decimal int: parsed
        ("scenario=two_groups", "seed=-1", "planner.w_goal=2"),
        ("scenario=two_groups", "+seed=9", "planner.w_goal=2"),
        ("scenario=swarm", "seed=8", "planner.w_goal=2"),  # another group
        ("seed=8", "seed=9"),
    ]
    for job in others:
        assert list(parsed_overrides(job)) == parse(list(job))
    assert parses == [list(job) for job in others]
