"""The log's contract: what `run.mcap` and `run.rrd` hold, shared by the writers and the readers.

A leaf: it imports nothing of the project (and nothing outside the standard library), so the
recorders (`troop.record`) and the post-processing stages (`pipelines`) can both depend on it
without depending on each other. Change a name here and both sides change together.
"""

from __future__ import annotations

from typing import Literal

# --- the run folder ---------------------------------------------------------------------------
LOG_FILE = "run.mcap"  # the log: the source of truth for everything downstream
RECORDING_FILE = "run.rrd"  # the Rerun recording
TIMING_FILE = "timing.json"  # wall-clock planner time per step (kept out of the byte-stable log)
METRICS_FILE = "metrics.json"  # run-level metrics (pipelines.metrics)
VEHICLES_TABLE = "vehicles"  # per-vehicle metrics: vehicles.parquet and vehicles.csv
DONE_FILE = "run.json"  # written last: the config's digest and the digest of every output
FAILED_FILE = "failed.json"  # a sweep job that failed: {"error": reason}
RECOVERED_FILE = "run.recovered.mcap"  # pipelines.recover: what survives of a run.mcap cut short
RUN_OUTPUTS = (  # what a run writes besides run.json (which lists those it wrote)
    LOG_FILE,
    RECORDING_FILE,
    TIMING_FILE,
    METRICS_FILE,
    f"{VEHICLES_TABLE}.parquet",
    f"{VEHICLES_TABLE}.csv",
)

# --- run.json: what marks a run folder complete, and what it must still hold ------------------
DONE_CONFIG = "config_digest"  # sha256 of the resolved config (troop.app.configs.digest)
DONE_OUTPUTS = "outputs"  # {file name: {SHA256: ..., SIZE: ...}} of each output written
DONE_WALL = "wall_seconds"  # the run's wall-clock time
SHA256, SIZE = "sha256", "size"  # a file's digest: sha256 of its bytes (hex), their number
# An older run.json lists its outputs by name only (no digests): nothing in it can be verified.

# --- MCAP topics ------------------------------------------------------------------------------
POSES = "/vehicles/poses"  # foxglove.PosesInFrame, one per pose k = 0..K
COSTS = "/vehicles/costs"  # troop.CostVectors, one per step k = 0..K-1
OBSTACLE_MAP = "/world/obstacle_map"  # foxglove.Grid, once
GOALS = "/world/goals"  # foxglove.SceneUpdate, once
OBSTACLES = "/world/obstacles"  # foxglove.SceneUpdate, once
OBSTACLE_POSES = "/world/obstacle_poses"  # foxglove.PosesInFrame per pose k = 0..K, when moving
SENSING = "/vehicles/sensing"  # troop.Sensing per pose k = 0..K, when sensing is not full
FRAME = "world"  # the frame id of every message
EPOCH_NS = 946_684_800 * 10**9  # 2000-01-01T00:00:00Z: log time of step 0 (then + k dt)
MAP_FIELD = "M_p"  # the Grid's one FLOAT32 field: eq. (12) over the workspace, row 0 lowest y

# --- the cost vectors (troop.CostVectors) -----------------------------------------------------
TERMS = ("goal", "obstacle", "neighbour", "composite")  # weighted terms; composite is their sum
COST_MESSAGE = "troop.CostVectors"  # one per step
COST_MESSAGE_FIELDS = {"timestamp": 1, "step": 2, "vehicles": 3}  # vehicles: repeated entries
VEHICLE_COSTS = "troop.VehicleCosts"  # one entry per recorded vehicle
VEHICLE_COSTS_FIELDS = {  # the terms: repeated float (length N); chosen, vehicle: fixed32
    **{term: number for number, term in enumerate(TERMS, start=1)},
    "chosen": 5,
    "arrived": 6,  # bool
    "vehicle": 7,
}

# --- what the troop sensed (troop.Sensing), one message per pose ------------------------------
SENSING_MESSAGE = "troop.Sensing"
SENSING_MESSAGE_FIELDS = {  # n_vehicles m, n_obstacles n: uint32; in_range, known: bytes
    "timestamp": 1,
    "step": 2,
    "n_vehicles": 3,
    "n_obstacles": 4,
    "in_range": 5,  # M_l (eq. 13): vehicle i senses obstacle j at pose k
    "known": 6,  # vehicle i plans with obstacle j at pose k
    "estimates": 7,  # one OBSTACLE_ESTIMATES entry per cost vehicle (troop.world cost_vehicles)
}
# in_range and known are (m, n) bool masks, row-major (vehicle by vehicle), 8 entries a byte,
# the first in the lowest bit: numpy.packbits(mask, bitorder=MASK_BIT_ORDER), the last byte
# padded with zeros; numpy.unpackbits(data, count=m * n, bitorder=MASK_BIT_ORDER) reads one.
MASK_BIT_ORDER: Literal["little"] = "little"
OBSTACLE_ESTIMATES = "troop.ObstacleEstimates"  # what one cost vehicle planned with at pose k
OBSTACLE_ESTIMATES_FIELDS = {  # vehicle: fixed32; x, y, width: repeated double, length n
    "vehicle": 1,
    "x": 2,  # the estimated centre of each obstacle (NaN where the vehicle does not know it)
    "y": 3,
    "width": 4,  # its width as planned: v_i, widened by the estimate's uncertainty
}

# --- metadata records (one JSON text per key) -------------------------------------------------
WORLD = "troop.world"  # everything needed to recompute every logged cost from the file alone
CONFIG = "troop.config"  # the resolved config without Hydra's section, one key per entry
WORLD_DIMENSIONS = "dimensions"  # troop.world key, only in 3-D: 3 (points [x, y, z], poses
# with z and a full quaternion turning +x onto the heading, `contour_directions` for the contour)
WORLD_MAP_HEIGHT = "obstacle_map_height"  # troop.world key, only in 3-D: the z of the
# /world/obstacle_map slice (the middle of the workspace's z range)
WORLD_MOTION = "obstacle_motion"  # troop.world key, only when obstacles move: MOTION_FIELDS
MOTION_FIELDS = ("kind", "speed_range", "prediction")  # constant_velocity or random_walk, ...
WORLD_SENSING = "sensing"  # troop.world key, only when sensing is not full: SENSING_FIELDS
SENSING_FIELDS = ("range", "memory", "neighbour_range", "position_noise", "widening")
STATUS = "troop.status"  # STATUS_FIELDS
STATUS_FIELDS = ("status", "steps", "reason")  # COMPLETE or INCOMPLETE, K, why it ended

COMPLETE, INCOMPLETE = "complete", "incomplete"  # troop.status `status`
ALL_ARRIVED, MAX_STEPS = "all arrived", "max_steps"  # troop.status `reason` of a complete run
FAILED = "failed"  # the aggregate's status of a run without a readable log (or a failed job)
UNLOGGED = "unlogged"  # the aggregate's status of a finished run told to write no log (record.mcap)

# --- tables and figures the pipelines write -------------------------------------------------
RUNS_TABLE, SUMMARY_TABLE = "runs", "summary"  # .parquet and .csv in a sweep folder
FIGURES_FOLDER = "figures"  # beside a run's log, or in a sweep folder

# --- colours ----------------------------------------------------------------------------------
GROUP_COLOURS = (  # matplotlib's tab10 as 8-bit RGB: a group looks the same in every output
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)


def group_colour(group: int) -> tuple[int, int, int]:
    """8-bit RGB of a group (the palette repeats after ten groups)."""
    return GROUP_COLOURS[group % len(GROUP_COLOURS)]
