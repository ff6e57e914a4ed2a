"""The memory a run will need, estimated from its config before anything is allocated.

Every large array of a run grows with a product of config values: the planner's (vehicles x
directions) cost arrays, the (vehicles x obstacles) pairs it scores, the sensing's memory of
(vehicles or 1) x obstacles x D estimates, the moving obstacles' (steps x obstacles x D) track,
the obstacle map's (cells^2 x obstacles) peaks, the Rerun recorder's blocks of poses and cost
vectors and the metrics stage's per-vehicle tallies (it streams the log: nothing grows with the
steps). `estimate` adds them up, each term named after the
key that drives it; `check_memory` refuses a run whose estimate exceeds the memory available
(MemAvailable, or the cgroup's limit when lower), naming the largest term's key. The factors
are measured peaks (README, "Bounds"), rounded up: the estimate errs high.

`TROOP_FORCE=1` in the environment runs it anyway. It is an environment variable, not a config
key: every config key is logged in run.mcap, and forcing changes nothing in what a run computes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from troop.config.schema import (
    Config,
    CostSelection,
    ObstacleMotion,
    SampledPlannerConfig,
    SensingMemory,
    Viewer,
)
from troop.core.planners import decision_width
from troop.core.scenario import max_steps_bound
from troop.errors import UserError
from troop.record.rerun.scale import block_steps_bound, filled_to

FORCE = "TROOP_FORCE"  # =1: run even when the estimate exceeds the available memory

BASE = 300 * 2**20  # the interpreter, numpy, scipy, Rerun and pandas, before any work
PER_COST_VALUE = 64  # planner: the (m, N) terms, their sum and temporaries, float64
PER_PAIR = 100  # planner: a (vehicle, obstacle) pair, its gap, its peak's affine form
PER_VEHICLE = 2048  # state, KD-trees, layout slots, placement distances, poses in the log
PER_SENSED_COORDINATE = 96  # sensing: a holder's coordinate of an obstacle in 12 float64 arrays
# (sums, estimates, velocities, this step's sightings and their temporaries; 90 B measured)
PER_TRACK_COORDINATE = 8  # moving obstacles: a centre's coordinate at one step, float64, kept
PER_TRACK_STEP = 144  # moving obstacles: one step's (n, D) array object and its list slot (136 B)
PER_MAP_PEAK = 128  # obstacle map: a (cell, obstacle) peak while the map is sampled
PER_MAP_CELL = 64  # obstacle map: the grid, the field, its image
PER_RECORDED_VEHICLE = 256 * 2**10  # Rerun: the entities and views of a cost vehicle
PER_BUFFERED_VALUE = 20  # Rerun: a cost value held until its block is sent (float32, copied),
# its bar chart's Arrow copy and a contour point's position, colour and radius
PER_BUFFERED_POSE = 192  # Rerun: a vehicle's pose held until its block is sent, and its
# columns (172 B measured: 1000 vehicles, blocks of 50 against 201 steps, +26 MB peak)
PER_TALLIED_VEHICLE = 8 * 2**10  # metrics: a vehicle's tallies, its last 101 distances (the
# stuck window), its decoded pose and its row of the table (about 4 KB measured)
SENSING_LAYERS = 32 * 2**20  # Rerun: the sensing layers and the known maps (25 to 30 MB
# measured at 1000 vehicles and 40 obstacles, whatever block_steps)
PER_SENSED_PAIR = 16  # metrics: a (vehicle, obstacle) first sighting and this pose's two masks


@dataclass(frozen=True)
class Term:
    what: str  # what it is, for the message
    bytes: int
    factors: tuple[tuple[str, int], ...]  # (config key, value) whose product it grows with

    @property
    def key(self) -> str:
        """The key to lower: its largest factor."""
        return max(self.factors, key=lambda factor: factor[1])[0]


def n_vehicles(config: Config) -> int:
    scenario = config.scenario
    return scenario.layout.n_vehicles if scenario.layout.n_vehicles > 0 else len(scenario.starts)


def cost_vehicles(config: Config, vehicles: int) -> int:
    costs = config.record.costs
    if costs.vehicles is CostSelection.all:
        return vehicles
    if costs.vehicles is CostSelection.first:
        return min(costs.first, vehicles)
    return len(set(costs.listed))


def estimate(config: Config) -> list[Term]:
    """The run's large allocations, largest first (a non-contour planner: its vehicles only)."""
    scenario, record = config.scenario, config.record
    m = n_vehicles(config)
    n = scenario.obstacles.count + len(scenario.obstacles.fixed)
    directions = decision_width(config.planner)  # L: N, or a decision's entries
    contour = isinstance(config.planner, SampledPlannerConfig)
    c = cost_vehicles(config, m)
    vehicles = (
        "scenario.layout.n_vehicles" if scenario.layout.n_vehicles else "scenario.starts",
        m,
    )
    sampled = ("planner.n_directions" if contour else "planner", directions)
    obstacles = ("scenario.obstacles.count", n)
    recorded = ("record.costs.vehicles", c)
    cells = record.map_cells**2
    terms = [
        Term(
            f"{m} vehicles x {directions} directions",
            m * directions * PER_COST_VALUE,
            (vehicles, sampled),
        ),
        Term(f"{m} vehicles", m * PER_VEHICLE, (vehicles,)),
        Term(f"{m} vehicles x {n} obstacles", m * n * PER_PAIR, (vehicles, obstacles)),
        Term(
            f"a {record.map_cells}^2 map of {n} obstacles",
            cells * (max(n, 1) * PER_MAP_PEAK + PER_MAP_CELL),
            (("record.map_cells", cells), obstacles),
        ),
    ]
    terms += world_terms(config, vehicles, obstacles)
    values = c * directions * 4  # goal, obstacle, neighbour, composite
    if record.rrd or record.viewer is not Viewer.none:
        held = m * (8 * scenario.dimensions + 9) + values * 4  # a held step's bytes, at least
        block = block_factor(record.block_steps, held, max_steps_bound(scenario), filled_to(record))
        terms += [
            Term(
                f"Rerun: {c} cost vehicles x {directions} directions, blocks of {block[1]} steps",
                c * PER_RECORDED_VEHICLE + block[1] * values * PER_BUFFERED_VALUE,
                (recorded, sampled, block),
            ),
            Term(
                f"Rerun: {m} poses, blocks of {block[1]} steps",
                block[1] * m * PER_BUFFERED_POSE * drawings(config),
                (vehicles, block),
            ),
        ]
        if not config.sensing.full:
            terms.append(Term("Rerun: what the troop senses", SENSING_LAYERS, (("sensing", 1),)))
    if record.mcap and record.metrics:
        terms.append(Term(f"metrics: {m} vehicles", m * PER_TALLIED_VEHICLE, (vehicles,)))
        if not config.sensing.full:
            terms.append(
                Term(
                    f"metrics: {m} vehicles sensing {n} obstacles",
                    m * n * PER_SENSED_PAIR,
                    (vehicles, obstacles),
                )
            )
    return sorted(terms, key=lambda term: term.bytes, reverse=True)


def block_factor(block_steps: int, held: int, max_steps: int, filled: int) -> tuple[str, int]:
    """The key and the steps of a Rerun block holding steps of at least `held` bytes each:
    `record.block_steps`, or `scenario.max_steps` when the run is shorter; filled up to
    `filled` bytes, a bound that no key sets (named after `record.rrd`, which drops it)."""
    steps = block_steps_bound(block_steps, held, filled)
    if max_steps <= steps:
        return "scenario.max_steps", max_steps
    return ("record.block_steps" if steps == block_steps else "record.rrd"), steps


def drawings(config: Config) -> int:
    """How many times the Rerun recording draws the poses: once in the plane, twice in 3-D (the
    3-D view and its top view)."""
    return 1 if config.scenario.dimensions == 2 else 2


def world_terms(
    config: Config, vehicles: tuple[str, int], obstacles: tuple[str, int]
) -> list[Term]:
    """The sensing's memory (one holder per vehicle, or one for the troop with `shared`) and
    the moving obstacles' track, kept for every step up to max_steps; none when they are off."""
    terms = []
    n = obstacles[1]
    if not config.sensing.full:
        shared = config.sensing.memory is SensingMemory.shared
        holders = 1 if shared else vehicles[1]
        terms.append(
            Term(
                f"sensing memory: {holders} holders x {n} obstacles",
                holders * n * config.scenario.dimensions * PER_SENSED_COORDINATE,
                (obstacles,) if shared else (vehicles, obstacles),
            )
        )
    steps = max_steps_bound(config.scenario)
    if config.scenario.obstacles.motion is not ObstacleMotion.static:
        terms.append(
            Term(
                f"moving obstacles: {n} obstacles x {steps} steps",
                steps * (n * config.scenario.dimensions * PER_TRACK_COORDINATE + PER_TRACK_STEP),
                (("scenario.max_steps", steps), obstacles),
            )
        )
    return terms


def available_memory() -> int | None:
    """Bytes this process may still allocate: MemAvailable, or the cgroup's room when lower;
    None when neither can be read."""
    found = [room for room in (meminfo_available(), cgroup_room()) if room is not None]
    if not found:
        try:
            return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError):
            return None
    return min(found)


def meminfo_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def cgroup_room() -> int | None:
    """A cgroup v2 memory limit less the usage, if this process has one."""
    folder = Path("/sys/fs/cgroup")
    try:
        limit = (folder / "memory.max").read_text().strip()
        if limit == "max":
            return None
        return int(limit) - int((folder / "memory.current").read_text())
    except (OSError, ValueError):
        return None


def size(count: float) -> str:
    for unit in ("B", "KB", "MB", "GB", "TB", "PB"):
        if count < 1024 or unit == "PB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1024
    raise AssertionError("unreachable")


def check_memory(config: Config, available: int | None = None) -> None:
    """Refuse a run whose estimate exceeds the available memory (unless TROOP_FORCE=1)."""
    if os.environ.get(FORCE) == "1":
        return
    room = available_memory() if available is None else available
    if room is None:
        return
    terms = estimate(config)
    total = BASE + sum(term.bytes for term in terms)
    if total <= room:
        return
    largest = terms[0]
    raise UserError(
        f"{largest.key}: this run needs about {size(total)} of memory "
        f"({largest.what}: {size(largest.bytes)}), {size(room)} is available; "
        f"lower {largest.key}, or set {FORCE}=1 in the environment to run it anyway"
    )
