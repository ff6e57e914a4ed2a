"""A corpus of bad inputs through the real CLI: each gives one line `troop: error: ...` naming the
key or the file, exit status 2, no traceback, and leaves nothing behind (no run folder at all).

The commands run in a thread pool, once per module, each from its own empty folder; every test
then reads its own case's outcome. On 2 cores the whole corpus takes well under a minute (the
`corpus` fixture prints its wall time).
"""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest
from support.cli import Result, output, troop

PER_CASE_SECONDS = 30  # a hang (say, obstacle placement without end) fails here, not in CI's


@dataclass(frozen=True)
class Bad:
    id: str
    args: tuple[str, ...]
    words: tuple[str, ...]  # in the one line, the first naming the key or the file


def bad(id: str, args: str | tuple[str, ...], *words: str) -> Bad:
    return Bad(id, (args,) if isinstance(args, str) else args, words)


FORCE = "TROOP_FORCE=1"
CORPUS = [
    # Hydra's composition: wrong types, unknown keys, unknown options
    bad("seed-not-int", "seed=abc", "seed", "abc"),
    bad("seed-float", "seed=1.5", "seed", "1.5"),
    bad("seed-empty", "seed=", "seed"),
    bad("directions-not-int", "planner.n_directions=many", "planner.n_directions", "many"),
    bad("bool-not-bool", "planner.perturbation.enabled=maybe", "planner.perturbation.enabled"),
    bad("int-as-list", "scenario.max_steps=[1,2]", "scenario.max_steps"),
    bad("list-as-int", "scenario.starts=5", "scenario.starts"),
    bad("point-as-int", "scenario.workspace.lower=3", "scenario.workspace.lower"),
    bad("enum-combine", "planner.obstacle_combine=mean", "planner.obstacle_combine", "mean"),
    bad("enum-clamp", "scenario.clamp_at=middle", "scenario.clamp_at", "middle"),
    bad("enum-costs", "record.costs.vehicles=some", "record.costs.vehicles", "some"),
    bad("unknown-key", "planner.foo=1", "planner.foo", "unknown key"),
    bad("unknown-scenario-key", "scenario.bogus=1", "scenario.bogus", "unknown key"),
    bad("unknown-top-key", "bogus=1", "bogus"),
    bad("added-key", "+planner.foo=1", "planner.foo", "unknown key"),
    bad("added-top-key", "+bogus=1", "bogus", "unknown key"),
    bad("forced-key", "++scenario.extra=2", "scenario.extra", "unknown key"),
    bad("deleted-key", "~seed", "seed", "no value given"),
    bad("deleted-section", "~scenario.obstacles", "scenario.obstacles"),
    bad("no-scenario", "scenario=nope", "scenario", "scenario/nope", "two_groups"),
    bad("empty-scenario", "scenario=", "scenario"),
    bad("no-planner", "planner=nope", "planner", "planner/nope", "paper"),
    bad("no-record", "record=nope", "record", "record/nope", "default"),
    bad("no-config-dir", ("--config-dir", "{missing}"), "--config-dir", "missing"),
    # the command line: malformed overrides and options
    bad("open-list", "seed=[", "seed=["),
    bad("open-range", "scenario.step_range=[0.1,", "scenario.step_range"),
    bad("no-key", "=3", "'=3'", "key"),
    bad("no-equals", "seed", "'seed'"),
    bad("unknown-option", "--bogus", "--bogus"),
    bad("show-config", ("--cfg", "job", "seed=abc"), "seed"),
    bad("sweep-composition", ("-m", "seed=1,abc"), "seed", "abc"),
    # a user's YAML (--config-dir): syntax, typos, types
    bad("yaml-syntax", ("--config-dir", "{conf}", "scenario=broken"), "broken.yaml:3:", "YAML"),
    bad("yaml-tab", ("--config-dir", "{conf}", "scenario=tabs"), "tabs.yaml:2:", "YAML"),
    bad("yaml-typo", ("--config-dir", "{conf}", "scenario=typo"), "scenario.n_agent", "typo.yaml"),
    bad("yaml-type", ("--config-dir", "{conf}", "scenario=badtype"), "scenario.max_steps"),
    bad("yaml-list", ("--config-dir", "{conf}", "scenario=alist"), "alist.yaml"),
    bad(
        "yaml-shipped-name",  # the user's two_groups.yaml is the one read (and refused)
        ("--config-dir", "{conf}", "scenario=two_groups"),
        "scenario.max_steps",
        "-5",
    ),
    # troop's value rules: ranges, finiteness, the physical bounds
    bad("directions", "planner.n_directions=2", "planner.n_directions", ">= 3"),
    bad("directions-count", "planner.n_directions=4294967296", "planner.n_directions"),
    bad("radius-zero", "planner.contour_radius=0", "planner.contour_radius"),
    bad("radius-huge", "planner.contour_radius=1e308", "planner.contour_radius", "1e+06"),
    bad("radius-inf", "planner.contour_radius=inf", "planner.contour_radius"),
    bad("radius-nan", "planner.contour_radius=nan", "planner.contour_radius"),
    bad("radius-workspace", "planner.contour_radius=100", "planner.contour_radius", "workspace"),
    bad("range-order", "scenario.step_range=[0.3,0.1]", "scenario.step_range"),
    bad("range-huge", "scenario.step_range=[1e300,1e308]", "scenario.step_range"),
    bad("range-workspace", "scenario.step_range=[0.1,40]", "scenario.step_range", "workspace"),
    bad("range-zero", "scenario.step_range=[0,0]", "scenario.step_range"),
    bad("w-goal-inf", "planner.w_goal=inf", "planner.w_goal"),
    bad("w-obstacle-neg", "planner.w_obstacle=-1", "planner.w_obstacle"),
    bad("w-neighbour-huge", "planner.w_neighbour=1e7", "planner.w_neighbour"),
    bad("width-tiny", "planner.neighbour_width=1e-300", "planner.neighbour_width"),
    bad("cutoff-zero", "planner.obstacle_cutoff=0", "planner.obstacle_cutoff"),
    bad("fraction-neg", "planner.perturbation.fraction=-0.5", "planner.perturbation.fraction"),
    bad("dt-inf", "scenario.dt=inf", "scenario.dt"),
    bad("dt-zero", "scenario.dt=0", "scenario.dt"),
    bad("steps-zero", "scenario.max_steps=0", "scenario.max_steps"),
    bad("steps-count", "scenario.max_steps=4294967296", "scenario.max_steps"),
    bad("log-clock", ("scenario.max_steps=100000000", "scenario.dt=100"), "scenario.max_steps"),
    bad("radius-neg", "scenario.vehicle_radius=-1", "scenario.vehicle_radius"),
    bad("safe-huge", "scenario.safe_distance=1e9", "scenario.safe_distance"),
    bad("tolerance-zero", "scenario.goal_tolerance=0", "scenario.goal_tolerance"),
    bad("core-neg", "scenario.core_radius=-1", "scenario.core_radius"),
    bad("workspace-huge", "scenario.workspace.upper=[1e7,15]", "scenario.workspace.upper"),
    bad("workspace-flat", "scenario.workspace.upper=[-20,15]", "scenario.workspace.upper"),
    bad(
        "start-outside",
        "scenario.starts=[[100.0,0.0],[0.0,0.0],[1.0,1.0],[2.0,2.0]]",
        "scenario.starts[0]",
        "inside the workspace",
    ),
    bad("start-int-outside", "scenario.starts=[[100,0],[0,0],[1,1],[2,2]]", "scenario.starts[0]"),
    bad("goal-huge", "scenario.goals=[[1e308,0],[10,10]]", "scenario.goals[0]"),
    bad("goals-short", "scenario.vehicle_goal=[0,0,1]", "scenario.vehicle_goal"),
    bad("goal-index", "scenario.vehicle_goal=[0,0,1,5]", "scenario.vehicle_goal[3]"),
    bad("layout-listed", "scenario.layout.n_vehicles=5", "scenario.layout.n_vehicles"),
    # 3-D (scenario.dimensions=3, scenario=aerial): points of three numbers, 2-D-only parts refused
    bad("dimensions", "scenario.dimensions=4", "scenario.dimensions", "one of 2, 3"),
    bad("box-mixed", "scenario.workspace.upper=[15,15,15]", "scenario.workspace.upper", "as many"),
    bad(
        "start-3d-in-plane",
        "scenario.starts=[[0,0,1],[1,1],[2,2],[3,3]]",
        "scenario.starts[0]",
        "[x, y] (scenario.dimensions=2)",
    ),
    bad(
        "start-2d-in-space",
        ("scenario=aerial", "scenario.starts=[[0,0],[1,1,1],[2,2,2],[3,3,3]]"),
        "scenario.starts[0]",
        "[x, y, z]",
    ),
    bad(
        "region-2d-in-space",
        ("scenario=aerial", "scenario.obstacles.region={lower:[0,0],upper:[1,1]}"),
        "scenario.obstacles.region.lower",
    ),
    bad("3d-khatib", ("scenario=aerial", "planner=khatib"), "planner", "2-D only"),
    bad("3d-orca", ("scenario=aerial", "planner=orca"), "planner", "2-D only"),
    bad(
        "3d-random-walk",
        ("scenario=aerial", "planner/escape=random_walk"),
        "planner.escape.strategy",
        "2-D only",
    ),
    bad("3d-sensing", ("scenario=aerial", "sensing=local"), "sensing", "2-D only"),
    bad("3d-layout", ("scenario=aerial", "scenario.layout.n_vehicles=8"), "scenario.layout", "2-D"),
    bad("obstacles-neg", "scenario.obstacles.count=-1", "scenario.obstacles.count"),
    bad(
        "no-room",
        ("scenario.obstacles.count=60", "scenario.obstacles.gap=5"),
        "scenario.obstacles",
        "60",
    ),
    bad(
        "tries-huge",  # was a silent hang
        ("scenario.obstacles.max_tries=1000000000000", "scenario.obstacles.count=60"),
        "scenario.obstacles.max_tries",
    ),
    bad("tries-zero", "scenario.obstacles.max_tries=0", "scenario.obstacles.max_tries"),
    bad("widths-zero", "scenario.obstacles.width_range=[0,1]", "scenario.obstacles.width_range"),
    bad("weights-huge", "scenario.obstacles.weight_range=[1,1e300]", "weight_range"),
    bad("region-outside", "scenario.obstacles.region.lower=[-30,-30]", "scenario.obstacles.region"),
    bad(
        "fixed-width",
        "scenario.obstacles.fixed=[{centre:[0,0],weight:1,width:0}]",
        "scenario.obstacles.fixed[0].width",
    ),
    # sensing and moving obstacles
    bad("range-neg", "sensing.range=-1", "sensing.range"),
    bad("sensing-range-zero", "sensing.range=0", "sensing.range"),
    bad("range-inf", "sensing.range=inf", "sensing.range"),
    bad("neighbour-range-neg", "sensing.neighbour_range=-2", "sensing.neighbour_range"),
    bad("noise-neg", "sensing.position_noise=-0.1", "sensing.position_noise"),
    bad("noise-nan", "sensing.position_noise=nan", "sensing.position_noise"),
    bad("widening-neg", "sensing.widening=-1", "sensing.widening"),
    bad("memory-kind", "sensing.memory=everything", "sensing.memory", "everything"),
    bad("no-sensing", "sensing=radar", "sensing", "sensing/radar", "full"),
    bad("motion-kind", "scenario.obstacles.motion=orbit", "scenario.obstacles.motion", "orbit"),
    bad("speeds-unordered", "scenario.obstacles.speed_range=[0.2,0.1]", "speed_range"),
    bad("speeds-neg", "scenario.obstacles.speed_range=[-0.1,0.1]", "speed_range"),
    bad("speeds-huge", "scenario.obstacles.speed_range=[0,1e300]", "speed_range"),
    bad(
        "moving-outside",
        (
            "scenario.obstacles.motion=random_walk",
            "scenario.obstacles.fixed=[{centre:[40,0],weight:1,width:1}]",
        ),
        "scenario.obstacles.fixed",
    ),
    bad("seed-neg", "seed=-1", "seed"),
    bad("seed-2**70", "seed=1180591620717411303424", "seed", "9223372036854775807"),
    bad("seed-2**63", "seed=9223372036854775808", "seed"),
    bad("map-cells-small", "record.map_cells=1", "record.map_cells"),
    bad("map-cells-huge", "record.map_cells=100000", "record.map_cells"),
    bad("block-zero", "record.block_steps=0", "record.block_steps"),
    bad("every-zero", "record.every=0", "record.every"),
    bad(
        "listed-missing",
        ("record.costs.vehicles=listed", "record.costs.listed=[1,4]"),
        "record.costs.listed[1]",
    ),
    bad("listed-neg", "record.costs.listed=[-1]", "record.costs.listed[0]"),
    bad("swarm-groups", ("scenario=swarm", "scenario.layout.n_groups=0"), "scenario.layout"),
    bad("swarm-spacing", ("scenario=swarm", "scenario.layout.spacing=0"), "scenario.layout"),
    bad(
        "swarm-too-wide",
        ("scenario=swarm", "scenario.layout.spacing=1e6"),
        "scenario.layout",
        "1e+06",
    ),
    bad(
        "swarm-count",
        ("scenario=swarm", "scenario.layout.n_vehicles=3000000000"),
        "scenario.layout.n_vehicles",
    ),
    bad("layout-kind", "scenario.layout.kind=spiral", "scenario.layout.kind", "spiral"),
    bad(
        "swarm-goal-spacing",
        ("scenario=swarm", "scenario.layout.goal_spacing=3"),
        "scenario.layout.goal_spacing",
        "crossing",
    ),
    bad("crowd-goal-spacing", ("scenario=crowd", "scenario.layout.goal_spacing=0"), "goal_spacing"),
    bad("crowd-no-room", ("scenario=crowd", "scenario.layout.n_vehicles=8"), "scenario.obstacles"),
    bad(
        "crowd-too-wide",
        ("scenario=crowd", "scenario.layout.spacing=1e6"),
        "scenario.layout",
        "1e+06",
    ),
    bad("safe-passes-zero", "scenario.safe_passes=0", "scenario.safe_passes"),
    bad(
        "core-guard-moving",
        ("scenario=crowd", "scenario.obstacles.motion=random_walk"),
        "scenario.core_guard",
    ),
    bad(
        "max-steps-null-zero-steps",
        ("scenario=crowd", "scenario.step_range=[0,0.2]"),
        "scenario.max_steps",
        "step_range",
    ),
    bad(
        "max-steps-derived-huge",
        ("scenario=crowd", "scenario.step_range=[1e-9,0.2]"),
        "scenario.max_steps",
    ),
    # memory: an estimate before any allocation, with the way to force it
    bad(
        "memory-directions",
        "planner.n_directions=1000000000",
        "planner.n_directions",
        "memory",
        FORCE,
    ),
    bad(
        "memory-vehicles",  # was 36 s and 7 GB before a MemoryError
        ("scenario=swarm", "scenario.layout.n_vehicles=100000000"),
        "scenario.layout.n_vehicles",
        "memory",
        FORCE,
    ),
    bad(
        "memory-map",
        ("scenario.obstacles.count=100000", "scenario.obstacles.max_tries=1"),
        "scenario.obstacles.count",
        "memory",
    ),
    # refused inside the run, once Hydra made its folder: that folder is removed again
    bad(
        "viewer-unreachable",
        ("record.viewer=connect", "record.viewer_url=rerun+http://127.0.0.1:1/proxy"),
        "record.viewer_url",
    ),
    # the run folder
    bad("run-dir-file", "hydra.run.dir={file}", "hydra.run.dir", "is a file"),
    bad("run-dir-in-file", "hydra.run.dir={file}/run", "hydra.run.dir", "a file"),
    # escape from local minima (planner/escape)
    bad("escape-option", "planner/escape=nope", "planner/escape", "virtual_obstacle"),
    bad("escape-strategy", "planner.escape.strategy=sideways", "planner.escape.strategy"),
    bad("escape-window", "planner.escape.window=0", "planner.escape.window", ">= 1"),
    bad("escape-progress", "planner.escape.min_progress=-1", "planner.escape.min_progress"),
    bad("escape-turn", "planner.escape.max_turn=4", "planner.escape.max_turn", "3.14159"),
    bad("escape-width", "planner.escape.obstacle_width=0", "planner.escape.obstacle_width"),
    bad("escape-unknown", "planner.escape.foo=1", "planner.escape.foo", "unknown key"),
]

USER_CONFIGS = {
    "broken.yaml": "name: broken\nstarts: [[1, 2]\ngoals: [[0, 0]]\n",
    "tabs.yaml": "name: tabs\n\tmax_steps: 3\n",
    "typo.yaml": "name: typo\nn_agent: 3\n",
    "badtype.yaml": "name: t\nmax_steps: abc\n",
    "alist.yaml": "- a\n- b\n",
    "two_groups.yaml": "max_steps: -5\n",
}
ALLOWED = {"sweep/sweep.json", "sweep/multirun.yaml"}  # a refused sweep: its record, no run


@dataclass(frozen=True)
class Outcome:
    result: Result
    seconds: float
    written: set[str]  # files below the case's folder afterwards


def run_case(shared: Path, case: Bad) -> Outcome:
    cwd = shared / "cases" / case.id
    cwd.mkdir(parents=True)
    places = {"conf": shared / "conf", "file": shared / "a_file", "missing": shared / "missing"}
    args = list(case.args)
    for name, place in places.items():
        args = [arg.replace(f"{{{name}}}", str(place)) for arg in args]
    chosen = any(arg.startswith("hydra.run.dir=") for arg in args)
    started = time.monotonic()
    try:
        result = troop(
            cwd,
            *args,
            "scenario.max_steps=5" if case.id.startswith("memory") else "record.rrd=true",
            run_dir=None if chosen else cwd / "run",
            sweep_dir=cwd / "sweep",
            timeout=PER_CASE_SECONDS * 2,
        )
    except subprocess.TimeoutExpired:  # a hang: this case fails, the others still run
        result = Result(args, returncode=-1, stdout="", stderr="timed out")
    seconds = time.monotonic() - started
    written = {str(p.relative_to(cwd)) for p in cwd.rglob("*") if not p.is_dir()}
    return Outcome(result, seconds, written)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Outcome]]:
    shared = tmp_path_factory.mktemp("corpus")
    (shared / "conf" / "scenario").mkdir(parents=True)
    for name, text in USER_CONFIGS.items():
        (shared / "conf" / "scenario" / name).write_text(text)
    (shared / "a_file").write_text("not a folder\n")
    started = time.monotonic()
    with ThreadPoolExecutor(max_workers=(os.cpu_count() or 2) + 1) as pool:
        outcomes = dict(
            zip(
                [c.id for c in CORPUS], pool.map(lambda c: run_case(shared, c), CORPUS), strict=True
            )
        )
    wall = time.monotonic() - started
    print(f"\nbad-input corpus: {len(CORPUS)} commands in {wall:.1f} s")
    yield outcomes
    assert (shared / "a_file").read_text() == "not a folder\n"


def test_the_corpus_is_large_and_distinct() -> None:
    assert len(CORPUS) >= 60
    assert len({case.id for case in CORPUS}) == len(CORPUS)


@pytest.mark.parametrize("case", CORPUS, ids=[case.id for case in CORPUS])
def test_bad_input_is_one_line_status_2_and_nothing_written(
    corpus: dict[str, Outcome], case: Bad
) -> None:
    outcome = corpus[case.id]
    result = outcome.result
    assert "Traceback" not in output(result), output(result)
    assert result.returncode == 2, output(result)
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("troop: error: "), result.stderr
    for word in case.words:
        assert word in lines[0], lines[0]
    assert outcome.written <= ALLOWED, outcome.written  # no run folder, no .hydra/, no run.log
    assert outcome.seconds < PER_CASE_SECONDS
