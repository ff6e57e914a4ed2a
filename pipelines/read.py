"""Read a run's log (`run.mcap`) into numpy arrays: the one place pipelines decode MCAP.
`log_stream` hands out one pose at a time (the metrics stage: memory bounded whatever the
length of the log), `read_run` the whole log at once (the figures).

Messages are decoded with the schemas stored in the file itself, so this module needs neither the
simulator nor its message classes. A missing, truncated or foreign file raises `LogError` with a
message naming the file; an incomplete run (stopped by an error or a signal) reads fine and says
so in `RunLog.complete`. A log cut short (SIGKILL, a power cut, a full disk: no footer) is salvaged
up to its last intact chunk: it reads as incomplete, its reason `truncated at step K (salvaged K
steps)`. A log finished before its first pose raises `IncompleteLog` (the run is incomplete, but
there is nothing to compute on).

Points are D-dimensional, D the world's `dimensions` (absent: 2): positions (m, D), headings
(m,) angles in the plane and (m, 3) unit vectors in 3-D, each the image of +x under its pose's
quaternion (`quaternion_headings`).

    python -m pipelines.read RUN.mcap   # prints a short description of the log
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from operator import attrgetter
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_protobuf.decoder import DecoderFactory

from pipelines.pose_bytes import POSES_SCHEMA, PoseMessage
from troop.log_contract import (
    COMPLETE,
    CONFIG,
    COSTS,
    INCOMPLETE,
    LOG_FILE,
    MASK_BIT_ORDER,
    OBSTACLE_MAP,
    OBSTACLE_POSES,
    POSES,
    SENSING,
    STATUS,
    TERMS,
    TIMING_FILE,
    WORLD,
    WORLD_DIMENSIONS,
    WORLD_MOTION,
    WORLD_SENSING,
)

MAGIC = b"\x89MCAP0\r\n"
READ_TOPICS = (POSES, COSTS, OBSTACLE_MAP, OBSTACLE_POSES, SENSING)
CONTOURS = ("contour_angles", "contour_directions")  # troop.world's contour: 2-D, 3-D
POSITION = ("position.x", "position.y", "position.z")
ORIENTATION = ("orientation.x", "orientation.y", "orientation.z", "orientation.w")
POSE_FIELDS = {  # what a pose is read from, per D: its position, then its heading's quaternion
    2: (*POSITION[:2], *ORIENTATION[2:]),  # a yaw: x = y = 0, only z and w are read
    3: (*POSITION, *ORIENTATION),
}
POSE_GETTERS = {d: attrgetter(*names) for d, names in POSE_FIELDS.items()}
POSE_COLUMNS = {  # where POSE_FIELDS are among a pose's (x, y, z, qx, qy, qz, qw) columns
    d: [(*POSITION, *ORIENTATION).index(name) for name in names] for d, names in POSE_FIELDS.items()
}
POINT_GETTERS = {d: attrgetter(*POSITION[:d]) for d in POSE_FIELDS}  # an obstacle's centre


class LogError(Exception):
    """A log that cannot be read: missing, truncated, corrupt or not a troop run."""

    status = "failed"  # how the aggregate lists its run


class IncompleteLog(LogError):
    """The log of a run that stopped before its first pose: readable, but no step to read."""

    status = INCOMPLETE


@dataclass(frozen=True)
class SensingLog:
    """What the troop sensed at poses k = 0..K (`/vehicles/sensing`): in the plane only (a
    3-D run has full knowledge, and its log no sensing)."""

    in_range: np.ndarray  # (K+1, m, n) bool M_l (eq. 13): vehicle i senses obstacle j
    known: np.ndarray  # (K+1, m, n) bool: vehicle i plans with obstacle j
    centres: np.ndarray  # (K+1, c, n, 2) the cost vehicles' estimates (NaN where not known)
    widths: np.ndarray  # (K+1, c, n) the widths they plan with (NaN where not known)

    @property
    def first_sensed(self) -> np.ndarray:
        """(m, n) the first pose at which vehicle i sensed obstacle j, -1 if never."""
        seen = self.in_range.any(axis=0)
        return np.where(seen, self.in_range.argmax(axis=0), -1)

    @property
    def discovered(self) -> np.ndarray:
        """(n,) the first pose at which any vehicle sensed obstacle j, -1 if never."""
        sensed = self.in_range.any(axis=1)  # (K+1, n)
        return np.where(sensed.any(axis=0), sensed.argmax(axis=0), -1)


@dataclass(frozen=True)
class LogHead:
    """What a log says besides its poses: where it is, how the run ended, its metadata."""

    path: Path
    status: str  # "complete" or "incomplete"
    reason: str  # "all arrived", "max_steps", or what stopped the run
    world: dict[str, Any]  # troop.world metadata, decoded
    config: dict[str, Any]  # troop.config metadata, decoded
    timing: dict[str, Any] | None  # timing.json beside the log, if there is one

    @property
    def complete(self) -> bool:
        return self.status == COMPLETE

    @property
    def dims(self) -> int:
        """D: 2 in the plane, 3 for an aerial troop (troop.world `dimensions`; absent: 2)."""
        return dimensions(self.world)

    @property
    def targets(self) -> np.ndarray:
        """(m, D) each vehicle's own goal point."""
        return self.points("vehicle_target")

    def world_array(self, key: str) -> np.ndarray:
        return np.asarray(self.world[key], dtype=float)

    def points(self, key: str) -> np.ndarray:
        """(p, D) the points troop.world lists under `key` (obstacle_centres, goals...)."""
        return self.world_array(key).reshape(-1, self.dims)


@dataclass(frozen=True)
class LoggedPose:
    """Pose k as logged: the vehicles' poses decoded, the other messages at pose k as they are."""

    positions: np.ndarray  # (m, D)
    headings: np.ndarray  # (m,) angles in the plane, (m, 3) unit vectors in 3-D
    costs: Any | None  # the troop.CostVectors message (None at the final pose)
    centres: np.ndarray | None  # (n, D) the obstacles' true centres (None: static obstacles)
    sensing: Any | None  # the troop.Sensing message (None: full knowledge)
    grid: Any | None  # the foxglove.Grid of M_p (logged once, with pose 0)


@dataclass(frozen=True)
class RunLog(LogHead):
    """A whole log in memory (`read_run`); `log_stream` reads one pose at a time instead."""

    positions: np.ndarray  # (K+1, m, D) poses k = 0..K
    headings: np.ndarray  # (K+1, m) angles in the plane, (K+1, m, 3) unit vectors in 3-D
    cost_vehicles: np.ndarray  # (c,) the vehicles whose cost vectors are logged
    costs: dict[str, np.ndarray]  # goal/obstacle/neighbour/composite: (K, c, N) float32
    chosen: np.ndarray  # (K, c) chosen direction index
    obstacle_map: np.ndarray  # (rows, cols) M_p, row 0 at the lowest y (3-D: a slice in z)
    obstacle_poses: np.ndarray | None = None  # (K+1, n, D) true centres per pose; None: static
    sensing: SensingLog | None = None  # None: full knowledge

    @property
    def steps(self) -> int:
        """K, the number of steps taken."""
        return len(self.positions) - 1

    @property
    def n_vehicles(self) -> int:
        return self.positions.shape[1]

    @property
    def true_centres(self) -> np.ndarray:
        """(K+1, n, D) every obstacle's true centre at each pose (static: the same at each)."""
        if self.obstacle_poses is not None:
            return self.obstacle_poses
        centres = self.points("obstacle_centres")
        return np.broadcast_to(centres, (len(self.positions), *centres.shape))


Stamped = tuple[int, str, Any]  # (log time, topic, decoded message)


def read_run(path: str | Path) -> RunLog:
    """Load `path` (a run.mcap, or a run folder holding one) whole. Raises LogError."""
    with log_stream(path) as (head, poses):
        return run_log(head, list(poses))


@contextmanager
def log_stream(
    path: str | Path, topics: tuple[str, ...] = READ_TOPICS
) -> Iterator[tuple[LogHead, Iterator[LoggedPose]]]:
    """The log at `path` (a run.mcap, or a run folder holding one): its head, and its poses one
    at a time in order (`topics`: the messages to decode beside the poses), the file open for
    the block. Memory stays that of a chunk of the log, whatever its length (a log cut short is
    salvaged in two passes over the file). Raises LogError, also while iterating."""
    path = Path(path)
    if path.is_dir():
        path = path / LOG_FILE
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    with ExitStack() as stack:
        with read_errors(path):
            if finished(path):
                file = stack.enter_context(path.open("rb"))
                head, messages = decode(path, file, topics)
            else:
                head, messages = salvaged(path, salvage(path), topics)
        yield head, guarded(path, logged_poses(head, messages))


@contextmanager
def read_errors(path: Path) -> Iterator[None]:
    """Any failure to decode the log at `path` as a LogError naming it."""
    try:
        yield
    except McapError as error:
        raise LogError(f"{path}: corrupt, not a readable MCAP file ({error})") from error
    except LogError:
        raise
    except Exception as error:  # any decoding failure (protobuf, zstd, record layout...)
        raise LogError(
            f"{path}: corrupt, truncated or not a troop run log ({type(error).__name__}: {error})"
        ) from error


def guarded(path: Path, poses: Iterator[LoggedPose]) -> Iterator[LoggedPose]:
    with read_errors(path):
        yield from poses


def finished(path: Path) -> bool:
    """Whether the file ends as a finished MCAP does; a cut-off one lacks the end. Raises
    LogError for a file that is not MCAP at all."""
    size = path.stat().st_size
    with path.open("rb") as file:
        head = file.read(len(MAGIC))
        file.seek(max(0, size - len(MAGIC)))
        tail = file.read()
    if size == 0:
        raise LogError(f"{path}: empty file (0 bytes): not an MCAP file")
    if head != MAGIC:
        raise LogError(f"{path}: not an MCAP file")
    return tail == MAGIC and size >= 2 * len(MAGIC)


def decode(path: Path, file: Any, topics: tuple[str, ...]) -> tuple[LogHead, Iterator[Stamped]]:
    """A finished log's head, and its messages of `topics` in the order written."""
    reader = make_reader(file, validate_crcs=True)
    if reader.get_summary() is None:
        raise LogError(
            f"{path}: truncated (no summary section): the run was killed or the file was cut"
        )
    metadata = {
        record.name: {key: json.loads(value) for key, value in record.metadata.items()}
        for record in reader.iter_metadata()
    }
    status = metadata.get(STATUS, {"status": INCOMPLETE, "reason": f"no {STATUS}"})
    messages = reader.iter_messages(topics=list(topics))  # log time: chunk by chunk
    decoders = Decoders(path)
    stamped = (
        (message.log_time, channel.topic, decoders.message(channel, schema, message.data))
        for schema, channel, message in messages
    )
    return log_head(path, metadata, status), stamped


class Decoders:
    """Each channel's protobuf decoder, made once; a poses message is kept as its bytes
    (`pose_bytes.PoseMessage`: read in place where it has troop's layout)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.factory = DecoderFactory()
        self.found: dict[int, Callable[[bytes], Any] | None] = {}

    def message(self, channel: Channel, schema: Schema | None, data: bytes) -> Any:
        if channel.id not in self.found:
            self.found[channel.id] = self.factory.decoder_for(channel.message_encoding, schema)
        decoder = self.found[channel.id]
        if decoder is None:
            raise LogError(f"{self.path}: {channel.topic} has no protobuf schema")
        if channel.topic == POSES and schema is not None and schema.name == POSES_SCHEMA:
            return PoseMessage(data, decoder)
        return decoder(data)


def log_head(path: Path, metadata: dict[str, dict[str, Any]], status: dict[str, Any]) -> LogHead:
    if WORLD not in metadata:
        raise LogError(f"{path}: not a troop run log (no {WORLD} metadata)")
    return LogHead(
        path=path,
        status=status["status"],
        reason=status.get("reason", ""),
        world=metadata[WORLD],
        config=metadata.get(CONFIG, {}),
        timing=read_timing(path.parent / TIMING_FILE),
    )


def logged_poses(head: LogHead, messages: Iterable[Stamped]) -> Iterator[LoggedPose]:
    """Pose by pose: the messages of one log time (one pose) together. A log cut short may end
    with messages written before a pose that is not there (dropped). Raises LogError when a pose
    lacks a message its options log, or when there is no pose at all."""
    count = 0
    for found in by_pose(messages):
        if POSES not in found:
            continue  # only at the end of a log cut short: the messages before a lost pose
        positions, headings = pose_array(found[POSES], head.dims)
        yield LoggedPose(
            positions,
            headings,
            found.get(COSTS),
            centres(head, found, count),
            per_pose(head, found, SENSING, WORLD_SENSING in head.world, count),
            found.get(OBSTACLE_MAP),
        )
        count += 1
    if count == 0:
        if head.status == INCOMPLETE:
            raise IncompleteLog(
                f"{head.path}: incomplete: interrupted before the first step ({head.reason})"
            )
        raise LogError(f"{head.path}: not a troop run log (no {POSES} messages)")


def by_pose(messages: Iterable[Stamped]) -> Iterator[dict[str, Any]]:
    """{topic: message} per log time, in order (a topic seen again starts the next pose too)."""
    found: dict[str, Any] = {}
    time = None
    for log_time, topic, message in messages:
        if found and (log_time != time or topic in found):
            yield found
            found = {}
        time, found[topic] = log_time, message
    if found:
        yield found


def per_pose(head: LogHead, found: dict[str, Any], topic: str, logged: bool, k: int) -> Any:
    """The message of `topic` at pose k when the log's options write one (else None)."""
    if not logged:
        return None
    if topic not in found:
        raise LogError(f"{head.path}: pose {k} has no {topic} message")
    return found[topic]


def centres(head: LogHead, found: dict[str, Any], k: int) -> np.ndarray | None:
    """(n, D) the obstacles' true centres at pose k, when they move (None when static)."""
    message = per_pose(head, found, OBSTACLE_POSES, WORLD_MOTION in head.world, k)
    if message is None:
        return None
    points = list(map(POINT_GETTERS[head.dims], message.poses))
    return np.array(points, dtype=float).reshape(len(head.world["obstacle_weights"]), head.dims)


def run_log(head: LogHead, poses: list[LoggedPose]) -> RunLog:
    """The RunLog of a log's head and all its poses."""
    sensing = [p.sensing for p in poses if p.sensing is not None]
    motion = [p.centres for p in poses if p.centres is not None]
    vehicles, terms, chosen = cost_arrays(
        [p.costs for p in poses if p.costs is not None], head.world
    )
    return RunLog(
        **{name: getattr(head, name) for name in LogHead.__dataclass_fields__},
        positions=np.stack([p.positions for p in poses]),
        headings=np.stack([p.headings for p in poses]),
        cost_vehicles=vehicles,
        costs=terms,
        chosen=chosen,
        obstacle_map=grid_array(poses[0].grid),
        obstacle_poses=np.stack(motion) if motion else None,
        sensing=sensing_log(head.world, sensing) if sensing else None,
    )


# --- a log cut short ---------------------------------------------------------------------------


@dataclass
class Salvage:
    """What survives of a log without its end: every record before the first one cut or corrupt
    (a chunk counts whole, checked against its CRC), in the order written. Its messages are
    counted, not kept: `messages` reads them again, one chunk at a time."""

    path: Path
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    intact: int = 0  # messages
    pose_count: int = 0  # of them, on the poses' topic
    chunks: int = 0  # intact chunks
    end: str = "the end of the data section"  # where salvage stopped

    def poses(self) -> int:
        """The number of poses that survive."""
        return self.pose_count

    def messages(self) -> Iterator[Message]:
        """The intact messages in the order written, read again from the file."""
        left = self.intact
        for record in intact_records(Salvage(self.path)):
            if left == 0:
                return
            if isinstance(record, Message):
                left -= 1
                yield record

    def decoded_metadata(self) -> dict[str, dict[str, Any]]:
        return {
            record.name: {key: json.loads(value) for key, value in record.metadata.items()}
            for record in self.metadata
        }


def salvage(path: Path) -> Salvage:
    """Read a log without its footer record by record, as `mcap recover` does, until a record
    is cut off or corrupt. Raises LogError when nothing of a troop run survives."""
    found = Salvage(path)
    for record in intact_records(found):
        keep(found, record)
    if not any(record.name == WORLD for record in found.metadata):
        kind = "corrupt" if finished(path) else "truncated (no footer)"
        raise LogError(
            f"{path}: {kind} and nothing of a troop run survives (no {WORLD} metadata before "
            "the first cut or corrupt record)"
        )
    return found


def intact_records(found: Salvage) -> Iterator[Any]:
    """The records of `found.path` (a chunk's one by one) up to the first cut or corrupt one;
    counts the intact chunks in `found` and says there where it stopped."""
    with found.path.open("rb") as file:
        size = found.path.stat().st_size
        records = StreamReader(file, emit_chunks=True, record_size_limit=size)
        try:
            for record in records.records:
                if isinstance(record, Chunk):
                    inner = breakup_chunk(record, validate_crc=True)
                    found.chunks += 1
                    yield from inner
                elif isinstance(record, DataEnd | Footer):
                    return  # the data section is whole: nothing was lost but the summary
                else:
                    yield record
        except Exception as error:  # a record cut off or corrupt: what came before stays
            found.end = (
                f"a cut or corrupt record after chunk {found.chunks} ({type(error).__name__})"
            )


def keep(found: Salvage, record: Any) -> None:
    if isinstance(record, Schema):
        found.schemas[record.id] = record
    elif isinstance(record, Channel):
        found.channels[record.id] = record
    elif isinstance(record, Metadata):
        found.metadata.append(record)
    elif isinstance(record, Message):
        found.intact += 1
        channel = found.channels.get(record.channel_id)
        found.pose_count += channel is not None and channel.topic == POSES


def salvaged(
    path: Path, found: Salvage, topics: tuple[str, ...]
) -> tuple[LogHead, Iterator[Stamped]]:
    """A salvaged log's head (incomplete, `truncated at step K (salvaged K steps)`) and its
    messages of `topics` in the order written."""
    decoders = Decoders(path)
    k = found.poses() - 1
    if k < 0:
        raise LogError(f"{path}: truncated before the first step: nothing to salvage")
    status = {"status": INCOMPLETE, "reason": f"truncated at step {k} (salvaged {k} steps)"}

    def messages() -> Iterator[Stamped]:
        for message in found.messages():
            channel = found.channels.get(message.channel_id)
            if channel is None or channel.topic not in topics:
                continue
            schema = found.schemas.get(channel.schema_id)
            yield message.log_time, channel.topic, decoders.message(channel, schema, message.data)

    return log_head(path, found.decoded_metadata(), status), messages()


def dimensions(world: dict[str, Any]) -> int:
    """D of a log's troop.world metadata: its `dimensions`, absent in the plane (2)."""
    return int(world.get(WORLD_DIMENSIONS, 2))


def pose_array(message: Any, dims: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """A PosesInFrame message of a D-dimensional run (decoded, or a `PoseMessage`) -> (m, D)
    positions and the headings its quaternions turn +x onto (`quaternion_headings`): (m,)
    angles in the plane, (m, 3) unit vectors in 3-D. troop's pose entries are read in place;
    any other message with one attribute getter per pose, of only the fields D needs."""
    if isinstance(message, PoseMessage):
        columns = message.columns()  # (m, 7) x, y, z, qx, qy, qz, qw
        if columns is not None:
            flat = columns[:, POSE_COLUMNS[dims]]
            return flat[:, :dims], quaternion_headings(flat[:, dims:])
        message = message.decoded()
    width = len(POSE_FIELDS[dims])
    flat = np.array(list(map(POSE_GETTERS[dims], message.poses)), dtype=float).reshape(-1, width)
    return flat[:, :dims], quaternion_headings(flat[:, dims:])


def quaternion_headings(quaternions: np.ndarray) -> np.ndarray:
    """What a pose's orientation turns the +x axis onto. (m, 2) columns (z, w) of a yaw (x = y
    = 0, the plane) -> (m,) angles 2 atan2(z, w); (m, 4) columns (x, y, z, w) -> (m, 3) unit
    vectors u = R(q) e_x = (1 - 2 (y^2 + z^2), 2 (x y + w z), 2 (x z - w y))."""
    if quaternions.shape[1] == 2:
        return 2.0 * np.arctan2(quaternions[:, 0], quaternions[:, 1])
    x, y, z, w = quaternions.T
    return np.stack([1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)], 1)


def cost_arrays(
    messages: list[Any], world: dict[str, Any]
) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """CostVectors messages -> vehicles (c,), terms {name: (K, c, L)} and chosen (K, c): L is
    the contour's N, or the number of entries a planner without one names in `decision`."""
    n = decision_width(world)
    vehicles = np.asarray(world.get("cost_vehicles", []), dtype=np.intp)
    if messages:
        vehicles = np.array([v.vehicle for v in messages[0].vehicles], dtype=np.intp)
    shape = (len(messages), len(vehicles), n)
    terms = {
        name: np.array(
            [getattr(v, name) for message in messages for v in message.vehicles], np.float32
        ).reshape(shape)
        for name in TERMS
    }
    chosen = np.array(
        [v.chosen for message in messages for v in message.vehicles], dtype=np.intp
    ).reshape(shape[:2])
    return vehicles, terms, chosen


def decision_width(world: dict[str, Any]) -> int:
    """L: the entries of each logged term vector (troop.world `decision`, else the contour's
    directions: `contour_angles` in the plane, `contour_directions` in 3-D)."""
    if "decision" in world:
        return len(world["decision"]["entries"])
    return len(next(world[key] for key in CONTOURS if key in world))


def unpacked(data: bytes, m: int, n: int) -> np.ndarray:
    """Row-major packed bits (log contract: MASK_BIT_ORDER) -> (m, n) bool."""
    bits = np.unpackbits(np.frombuffer(data, np.uint8), count=m * n, bitorder=MASK_BIT_ORDER)
    return bits.reshape(m, n).astype(bool)


def sensing_log(world: dict[str, Any], messages: list[Any]) -> SensingLog:
    """troop.Sensing messages, one per pose -> SensingLog."""
    m, n = world["n_vehicles"], len(world["obstacle_weights"])
    c = len(messages[0].estimates)
    estimates = np.array(  # (K+1, c, 3, n): x, y, width of each cost vehicle's obstacles
        [[(e.x, e.y, e.width) for e in message.estimates] for message in messages], float
    ).reshape(len(messages), c, 3, n)
    return SensingLog(
        in_range=np.stack([unpacked(message.in_range, m, n) for message in messages]),
        known=np.stack([unpacked(message.known, m, n) for message in messages]),
        centres=np.moveaxis(estimates[:, :, :2], 2, 3),
        widths=estimates[:, :, 2],
    )


def grid_array(grid: Any) -> np.ndarray:
    """foxglove.Grid of one FLOAT32 field -> (rows, cols)."""
    if grid is None:
        return np.zeros((0, 0), dtype=np.float32)
    values = np.frombuffer(grid.data, dtype="<f4")
    return values.reshape(-1, grid.column_count)


def read_timing(path: Path) -> dict[str, Any] | None:
    """timing.json beside the log, or None when there is none or it is not a JSON object."""
    try:
        timing = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError):
        return None
    return timing if isinstance(timing, dict) else None


def each_run(stage: str, paths: list[Path], work: Callable[[Path], str]) -> int:
    """Run a stage's `work` on every path, printing its line or a one-line error.

    Returns the exit status: 1 if any path failed (the others still get their results).
    """
    failed = 0
    for path in paths:
        try:
            print(work(path))
        except LogError as error:
            print(f"pipelines.{stage}: error: {error}", file=sys.stderr)
            failed += 1
    return 1 if failed else 0


def describe(path: Path) -> str:
    log = read_run(path)
    space = "" if log.dims == 2 else f", in {log.dims}-D"
    return (
        f"{log.path}: {log.status} ({log.reason}), {log.steps} steps, {log.n_vehicles} "
        f"vehicles{space}, cost vectors of {len(log.cost_vehicles)}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.read", description="Describe a run's log (run.mcap)."
    )
    parser.add_argument("paths", nargs="+", type=Path, help="run.mcap files or run folders")
    return each_run("read", parser.parse_args(argv).paths, describe)


if __name__ == "__main__":
    sys.exit(main())
