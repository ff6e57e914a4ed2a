"""Protobuf wire format for batches of fixed-size submessages, built with numpy.

A repeated submessage field (poses, vehicles) is encoded as one (m, L) byte array, column block by
column block, instead of one library call per entry. Zero values are written explicitly, which is
valid protobuf (readers merge them as usual) and keeps every entry the same size. Protobuf fields
concatenate, so `header.SerializeToString() + rows.tobytes()` is the whole message.
"""

from __future__ import annotations

import numpy as np

VARINT, FIXED64, LENGTH, FIXED32 = 0, 1, 2, 5


def varint(value: int) -> bytes:
    """The base-128 varint of a non-negative integer."""
    out = bytearray()
    while True:
        low, value = value & 0x7F, value >> 7
        out.append(low | (0x80 if value else 0))
        if not value:
            return bytes(out)


def key(number: int, wire_type: int, rows: int) -> np.ndarray:
    """(rows, k) the field key of `number` repeated on every row."""
    return repeated(varint(number << 3 | wire_type), rows)


def repeated(encoded: bytes, rows: int) -> np.ndarray:
    """(rows, len(encoded)) the bytes on every row (np.repeat: a quarter of np.tile's cost)."""
    return np.repeat(np.frombuffer(encoded, np.uint8)[None], rows, axis=0)


def doubles(number: int, values: np.ndarray) -> np.ndarray:
    """(m,) float64 -> (m, 9): a double field on every row."""
    raw = np.ascontiguousarray(values, dtype="<f8").view(np.uint8).reshape(-1, 8)
    return np.hstack([key(number, FIXED64, len(raw)), raw])


def fixed32s(number: int, values: np.ndarray) -> np.ndarray:
    """(m,) unsigned ints -> (m, 5): a fixed32 field on every row."""
    raw = np.ascontiguousarray(values, dtype="<u4").view(np.uint8).reshape(-1, 4)
    return np.hstack([key(number, FIXED32, len(raw)), raw])


def bools(number: int, values: np.ndarray) -> np.ndarray:
    """(m,) bool -> (m, 2): a bool field on every row."""
    return np.hstack([key(number, VARINT, len(values)), values.astype(np.uint8)[:, None]])


def packed_floats(number: int, values: np.ndarray) -> np.ndarray:
    """(m, N) -> (m, k + 4N): a packed repeated float field on every row."""
    raw = np.ascontiguousarray(values, dtype="<f4").view(np.uint8)
    return submessages(number, raw.reshape(len(values), 4 * values.shape[1]))


def packed_doubles(number: int, values: np.ndarray) -> np.ndarray:
    """(m, N) -> (m, k + 8N): a packed repeated double field on every row."""
    raw = np.ascontiguousarray(values, dtype="<f8").view(np.uint8)
    return submessages(number, raw.reshape(len(values), 8 * values.shape[1]))


def submessages(number: int, rows: np.ndarray) -> np.ndarray:
    """(m, L) encoded rows -> (m, k + L): each row as a length-delimited field `number`."""
    length = repeated(varint(rows.shape[1]), len(rows))
    return np.hstack([key(number, LENGTH, len(rows)), length, rows])
