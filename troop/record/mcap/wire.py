"""Protobuf wire format for batches of fixed-size submessages, built with numpy.

A repeated submessage field (poses, vehicles) is encoded as one (m, L) byte array: its entries
share one layout, every field present (zero values written explicitly, which is valid protobuf:
readers merge them as usual; it keeps every entry the same size). A `Layout` (`layout`, built
once per entry shape by the messages that use it) is a template row holding every key and
length, and where each value goes; `Layout.encode` copies the template m times and writes each
value column into its slot. Protobuf fields concatenate, so
`header.SerializeToString() + rows.tobytes()` is the whole message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

VARINT, FIXED64, LENGTH, FIXED32 = 0, 1, 2, 5
LEAVES = {  # kind -> (wire type, little-endian value type); packed kinds are length-delimited
    "double": (FIXED64, "<f8"),
    "fixed32": (FIXED32, "<u4"),
    "bool": (VARINT, "u1"),
    "floats": (LENGTH, "<f4"),
    "doubles": (LENGTH, "<f8"),
}
PACKED = ("floats", "doubles")


def varint(value: int) -> bytes:
    """The base-128 varint of a non-negative integer."""
    out = bytearray()
    while True:
        low, value = value & 0x7F, value >> 7
        out.append(low | (0x80 if value else 0))
        if not value:
            return bytes(out)


def key(number: int, wire_type: int) -> bytes:
    """A field's key."""
    return varint(number << 3 | wire_type)


@dataclass(frozen=True)
class Leaf:
    """A scalar field (double, fixed32, bool) or a packed repeated one of `count` values."""

    number: int
    kind: str  # a key of LEAVES
    count: int = 1


@dataclass(frozen=True)
class Message:
    """A submessage field of fixed-size fields, in order."""

    number: int
    fields: tuple[Leaf | Message, ...]


@dataclass(frozen=True)
class Slot:
    offset: int  # in the row
    dtype: str
    count: int  # values per row


@dataclass(frozen=True)
class Layout:
    """One entry's bytes with its values zero, and the slot of every leaf in field order."""

    template: np.ndarray  # (L,) uint8
    slots: tuple[Slot, ...]

    def encode(self, *values: np.ndarray) -> np.ndarray:
        """Each leaf's values, (m,) or (m, count), in field order -> (m, L) encoded entries."""
        rows = np.repeat(self.template[None], len(values[0]), axis=0)
        for slot, value in zip(self.slots, values, strict=True):
            raw = np.ascontiguousarray(value, dtype=slot.dtype).view(np.uint8)
            width = np.dtype(slot.dtype).itemsize * slot.count
            rows[:, slot.offset : slot.offset + width] = raw.reshape(len(rows), width)
        return rows


def encoded(field: Leaf | Message) -> tuple[bytes, list[Slot]]:
    """A field's bytes with zero values, and its leaves' slots (offsets within them)."""
    if isinstance(field, Message):
        content, slots = b"", []
        for inner in field.fields:
            data, inner_slots = encoded(inner)
            slots += [Slot(s.offset + len(content), s.dtype, s.count) for s in inner_slots]
            content += data
        head = key(field.number, LENGTH) + varint(len(content))
        return head + content, [Slot(s.offset + len(head), s.dtype, s.count) for s in slots]
    wire_type, dtype = LEAVES[field.kind]
    size = np.dtype(dtype).itemsize * field.count
    head = key(field.number, wire_type) + (varint(size) if field.kind in PACKED else b"")
    return head + bytes(size), [Slot(len(head), dtype, field.count)]


def layout(entry: Message) -> Layout:
    """The layout of the repeated submessage field `entry`."""
    data, slots = encoded(entry)
    template = np.frombuffer(data, np.uint8)
    return Layout(template, tuple(slots))
