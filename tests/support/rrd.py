"""Reading `run.rrd` back in tests: with Rerun's own `RrdReader` and `rerun rrd verify`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr

from support.cli import rerun


def read(path: Path, entity: str, component: str) -> tuple[np.ndarray, list[Any]]:
    """(steps, values per row) of one component of one entity, in step order."""
    chunks = rr.chunk.RrdReader(path).stream().filter(content=entity, has_timeline="step")
    batches = [chunk.to_record_batch() for chunk in chunks.to_chunks()]
    batches = [b for b in batches if component in b.schema.names]
    assert batches, f"{path}: no {component} of {entity} on the step timeline"
    steps = np.concatenate([b.column("step").to_numpy() for b in batches])
    values = pa.concat_arrays([b.column(component) for b in batches])
    order = np.argsort(steps, kind="stable")
    return steps[order], [values[int(i)] for i in order]


def read_points(path: Path, entity: str, component: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, (rows, n, 2) float32) of a Vec2D component with n instances per row."""
    steps, rows = read(path, entity, component)
    points = np.array([row.values.flatten().to_numpy() for row in rows], dtype=np.float32)
    return steps, points.reshape(len(rows), -1, 2)


def read_scalars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    steps, rows = read(path, entity, "Scalars:scalars")
    return steps, np.array([row.values.to_numpy()[0] for row in rows])


def read_bars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, (rows, N)) bar chart values."""
    steps, rows = read(path, entity, "BarChart:values")
    bars = []
    for row in rows:
        (tensor,) = row.as_py()
        assert tensor["shape"] == [len(tensor["buffer"])]
        bars.append(tensor["buffer"])
    return steps, np.array(bars, dtype=np.float32)


def step_rows(path: Path) -> dict[str, list[dict[str, Any]]]:
    """Every row on the step timeline by entity, in step order: its step and its components'
    values (what a file holds, whatever the blocks it was sent in)."""
    rows: dict[str, list[dict[str, Any]]] = {}
    for chunk in rr.chunk.RrdReader(path).stream().filter(has_timeline="step").to_chunks():
        for row in chunk.to_record_batch().to_pylist():
            kept = {k: v for k, v in row.items() if k == "step" or ":" in k}
            rows.setdefault(chunk.entity_path, []).append(kept)
    return {entity: sorted(found, key=lambda row: row["step"]) for entity, found in rows.items()}


def step_chunks(path: Path, entity: str) -> int:
    """How many chunks of `entity` are on the step timeline (how many blocks sent it)."""
    chunks = rr.chunk.RrdReader(path).stream().filter(content=entity, has_timeline="step")
    return len(chunks.to_chunks())


def static_rows(path: Path, entity: str) -> list[dict[str, Any]]:
    """The static rows of `entity`, in the order they were written (the last one holds)."""
    chunks = rr.chunk.RrdReader(path).stream().filter(content=entity, is_static=True)
    return [row for chunk in chunks.to_chunks() for row in chunk.to_record_batch().to_pylist()]


def entities(path: Path) -> set[str]:
    return {chunk.entity_path for chunk in rr.chunk.RrdReader(path).stream().to_chunks()}


def verify(path: Path) -> None:
    """`rerun rrd verify`: the file is a valid recording."""
    done = rerun("rrd", "verify", path, timeout=60)
    assert done.returncode == 0, done.stderr


def blueprint_parts(path: Path) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
    """The default blueprint stored in `path`: views and containers by id ("view/<uuid>",
    "container/<uuid>"), each the union of its rows (class_identifier, display_name,
    space_origin; container_kind, contents)."""
    reader = rr.chunk.RrdReader(path)
    (store,) = reader.blueprints()
    parts: dict[str, dict[str, Any]] = {}
    for chunk in reader.stream(store=store).to_chunks():
        kind, _, rest = chunk.entity_path.strip("/").partition("/")
        if kind not in ("view", "container") or "/" in rest:
            continue
        for row in chunk.to_record_batch().to_pylist():
            fields = {k.split(":")[-1]: v for k, v in row.items() if ":" in k and v is not None}
            parts.setdefault(f"{kind}/{rest}", {}).update(fields)
    views = {key: part for key, part in parts.items() if key.startswith("view/")}
    containers = {key: part for key, part in parts.items() if key.startswith("container/")}
    return views, containers
