"""troop.core.worlds: many seeds stepped as one troop give, world by world, the very records
their runs alone give (every array byte for byte), without recording anything."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from troop.config.schema import Config, ObstacleCombine
from troop.core.loop import run_steps
from troop.core.peaks import peaks_on_contour
from troop.core.planners import make_planner
from troop.core.planners.contour import ContourPlanner
from troop.core.scenario import build_scenario
from troop.core.seeding import stream
from troop.core.state import StepRecord
from troop.core.worlds import (
    DRAWN,
    Draws,
    batchable,
    peaks_by_world,
    simulate_worlds,
    world_chunks,
)

FIELDS = ("positions", "displacement", "headings", "arrived", "arrival_step")
TERMS = ("goal", "obstacle", "neighbour", "composite")


def same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_records(alone: list[StepRecord], batched: list[StepRecord]) -> None:
    assert [r.step for r in alone] == [r.step for r in batched]
    for a, b in zip(alone, batched, strict=True):
        assert all(same(getattr(a.state, f), getattr(b.state, f)) for f in FIELDS), a.step
        assert repr(a.min_separation) == repr(b.min_separation), a.step
        assert (a.costs is None) == (b.costs is None)
        if a.costs is not None and b.costs is not None:
            assert all(same(getattr(a.costs, t), getattr(b.costs, t)) for t in TERMS), a.step


@pytest.mark.parametrize(
    "overrides",
    [
        ("scenario=two_groups", "scenario.max_steps=300"),
        (  # a generated layout (a workspace per seed), clamped at the start, symmetric
            "scenario=swarm",
            "scenario.layout.n_vehicles=9",
            "scenario.max_steps=40",
            "scenario.clamp_at=start",
            "planner.perturbation.side=symmetric",
        ),
    ],
)
def test_every_world_steps_as_it_does_alone(
    compose_config: Callable[..., Config], overrides: tuple[str, ...]
) -> None:
    configs = [replace(compose_config(*overrides), seed=seed) for seed in (0, 1, 5)]
    scenarios = [build_scenario(c.scenario, c.seed) for c in configs]
    planners = [make_planner(c.planner, s) for c, s in zip(configs, scenarios, strict=True)]
    assert all(batchable(*job) for job in zip(configs, scenarios, planners, strict=True))
    batched: dict[int, list[StepRecord]] = {w: [] for w in range(len(configs))}
    rngs = [stream(c.seed, "perturbation") for c in configs]
    planner = planners[0]
    assert isinstance(planner, ContourPlanner)
    for pose in simulate_worlds(scenarios, planner, rngs):
        for w, record in pose.records():
            batched[w].append(record)
    lengths = set()
    for w, job in enumerate(zip(configs, scenarios, planners, strict=True)):
        alone = list(run_steps(*job))
        assert_same_records(alone, batched[w])
        lengths.add(len(alone))
    if "scenario=two_groups" in overrides:
        assert len(lengths) > 1  # worlds that end at different steps leave the batch


def test_runs_the_batch_cannot_step_exactly_are_not_batchable(
    compose_config: Callable[..., Config],
) -> None:
    for overrides, expected in [
        (("scenario=two_groups",), True),
        (("scenario=passino",), False),  # one vehicle: its goal term is a 1-row matmul
        (("scenario=two_groups", "planner=khatib"), False),
        (("scenario=moving",), False),
        (("scenario=unknown",), False),
        (("scenario=two_groups", "planner/escape=virtual_obstacle"), False),
        (("scenario=aerial",), False),  # 3-D: run alone (the batched steps are the plane's)
    ]:
        config = compose_config(*overrides)
        scenario = build_scenario(config.scenario, config.seed)
        assert batchable(config, scenario, make_planner(config.planner, scenario)) is expected


def test_world_chunks_hold_whole_worlds() -> None:
    chunks = world_chunks(np.array([0, 2, 3, 0, 1, 4, 4, 0]), limit=6)
    assert chunks == [(1, 5), (5, 6), (6, 8)]  # worlds without rows go along
    assert world_chunks(np.array([0, 0]), limit=6) == []
    assert world_chunks(np.array([7, 2]), limit=6) == [(0, 1), (1, 2)]
    assert world_chunks(np.array([7, 0, 0, 2]), limit=6) == [(0, 1), (3, 4)]


def greedy_chunks(counts: list[int], limit: int) -> list[tuple[int, int]]:
    """world_chunks world by world: a run closes when the next world's rows would overflow it."""
    chunks: list[tuple[int, int]] = []
    first, total = 0, 0
    for w, count in enumerate(counts):
        if total and total + count > limit:
            chunks.append((first, w))
            first, total = w, 0
        if count == 0 and total == 0:
            first = w + 1
        total += count
    if total:
        chunks.append((first, len(counts)))
    return chunks


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(0, 9), max_size=40), st.integers(1, 12))
def test_world_chunks_are_the_greedy_runs(counts: list[int], limit: int) -> None:
    assert world_chunks(np.array(counts, dtype=np.intp), limit) == greedy_chunks(counts, limit)


SMALL = np.array([0, 1, 2, 5, 1, 1, 3, 0, 4])  # worlds of 0, 1 and more peak rows
MANY = np.random.default_rng(3).integers(0, 7, size=1500)  # ~4,500 rows: blocks of 3,640


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("combine", list(ObstacleCombine))
@pytest.mark.parametrize("counts", [SMALL, MANY], ids=["one block", "blocks of worlds"])
def test_peaks_by_world_are_each_worlds_own_call(
    dtype: type, combine: ObstacleCombine, counts: np.ndarray
) -> None:
    """Also with the exponent floor needed in one world only (its peaks far away)."""
    rng = np.random.default_rng(7)
    m = 3
    positions = rng.normal(size=(m * len(counts), 2))
    owner = np.concatenate(
        [np.sort(rng.integers(w * m, (w + 1) * m, size=c)) for w, c in enumerate(counts)]
    )
    peaks = positions[owner] + rng.normal(size=(len(owner), 2))
    widths, weights = rng.uniform(0.5, 2.0, len(owner)), rng.uniform(1.0, 8.0, len(owner))
    far = slice(int(np.sum(counts[:3])), int(np.sum(counts[:4])))  # world 3's peaks
    peaks[far] += 100.0  # exponents near -10,000: below EXPONENT_FLOOR
    angles = np.arange(36) * (2 * np.pi / 36)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    got = peaks_by_world(
        positions, m, directions, 1.0, owner, peaks, widths, weights, combine, dtype
    )
    edges = np.concatenate([[0], np.cumsum(counts)])
    for w in range(len(counts)):
        k = slice(edges[w], edges[w + 1])
        rows = slice(w * m, (w + 1) * m)
        own = peaks_on_contour(
            positions[rows], directions, 1.0, owner[k] - w * m, peaks[k], widths[k],
            weights[k], combine, dtype,
        )  # fmt: skip
        assert same(got[rows], own), w


def test_draws_are_each_worlds_calls_of_its_own_stream() -> None:
    """Blocks of DRAWN steps give each live world the (2, m) draws that step-by-step calls of
    its own Generator give, across block boundaries, while worlds leave the batch."""
    m, steps = 3, 2 * DRAWN + 5
    draws = Draws([np.random.default_rng(s) for s in range(4)], m)
    alone = [np.random.default_rng(s) for s in range(4)]
    for k in range(steps):
        live = np.array([0, 1, 2, 3] if k < DRAWN + 2 else [1, 3])
        expected = np.concatenate([alone[w].random((2, m)) for w in live], axis=1)
        assert same(draws.at(k, live), expected), k
