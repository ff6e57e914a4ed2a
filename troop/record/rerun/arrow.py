"""Arrow columns that `rerun-sdk` 0.41 has no batch constructor for (the code tied to its
Arrow types): bar-chart tensors per row, two-point line strips (trails, in 2-D or 3-D), and
columns of ready arrays."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr

TENSOR_TYPE = rr.components.TensorDataBatch(np.zeros(1, np.float32)).as_arrow_array().type
STRIPS: dict[int, type[rr.LineStrips2D] | type[rr.LineStrips3D]] = {  # per dimension D
    2: rr.LineStrips2D,
    3: rr.LineStrips3D,
}
STRIP_TYPES = {  # the Arrow type of a line strip of D-dimensional points
    2: rr.components.LineStrip2DBatch([[[0.0, 0.0], [1.0, 1.0]]]).as_arrow_array().type,
    3: rr.components.LineStrip3DBatch([[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]]).as_arrow_array().type,
}


class ArrowBatch:
    """A ready-made Arrow array where Rerun expects a component batch."""

    def __init__(self, array: pa.Array) -> None:
        self.array = array

    def as_arrow_array(self) -> pa.Array:
        return self.array


def tensor_rows(values: np.ndarray) -> pa.Array:
    """(rows, n) -> Arrow TensorData: `rows` 1-D float32 tensors of length n (bar chart values).

    `rr.BarChart.columns` takes a single tensor, so the column is built here directly.
    """
    rows, n = values.shape
    starts = np.arange(rows + 1, dtype=np.int32)
    shape = pa.ListArray.from_arrays(
        pa.array(starts), pa.array(np.full(rows, n, np.uint64)), type=TENSOR_TYPE["shape"].type
    )
    names = pa.nulls(rows, TENSOR_TYPE["names"].type)
    union = TENSOR_TYPE["buffer"].type
    f32 = [field.name for field in union].index("F32")
    children = [pa.nulls(0, type=field.type) for field in union]
    children[f32] = pa.ListArray.from_arrays(
        pa.array(starts * n),
        pa.array(np.ascontiguousarray(values, dtype=np.float32).ravel()),
        type=union[f32].type,
    )
    type_ids = pa.py_buffer(np.full(rows, union.type_codes[f32], np.int8))
    buffer = pa.Array.from_buffers(
        type=union,
        length=rows,
        buffers=[None, type_ids, pa.py_buffer(starts[:-1])],
        children=children,
    )
    return pa.StructArray.from_arrays([shape, names, buffer], fields=list(TENSOR_TYPE))


def segment_strips(segments: np.ndarray) -> pa.Array:
    """(n, 2, D) -> Arrow LineStrip2D (D = 2) or LineStrip3D (D = 3): n strips of two points
    (cheaper than the generic path)."""
    strip_type = STRIP_TYPES[segments.shape[-1]]
    points = pa.FixedSizeListArray.from_arrays(
        pa.array(np.ascontiguousarray(segments, dtype=np.float32).ravel()),
        type=strip_type.value_type,
    )
    offsets = pa.array(np.arange(0, 2 * len(segments) + 1, 2, dtype=np.int32))
    return pa.ListArray.from_arrays(offsets, points, type=strip_type)


def column(
    descriptor: rr.ComponentDescriptor, array: pa.Array, lengths: np.ndarray | None = None
) -> rr.ComponentColumn:
    """A column of `array`'s rows split into `lengths` rows per step (default: one)."""
    return rr.ComponentColumn(descriptor, ArrowBatch(array), lengths=lengths)


def trail_column(
    previous: np.ndarray | None, steps: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, rr.ComponentColumn] | None:
    """Trails of (s, p, D) points at `steps`: at step k one segment per point from k-1 to k,
    `previous` (p, D) at the step before the first (None at k = 0: no segment there).
    -> (the steps with segments, their LineStrips2D or LineStrips3D column), or None if there
    are none."""
    if previous is None:
        before, steps, points = points[:-1], steps[1:], points[1:]
    else:
        before = np.concatenate([previous[None], points[:-1]])
    if len(steps) == 0:
        return None
    dims = points.shape[-1]
    segments = np.stack([before, points], axis=2).reshape(-1, 2, dims)
    lengths = np.full(len(steps), points.shape[1])
    return steps, column(STRIPS[dims].descriptor_strips(), segment_strips(segments), lengths)
