"""`troop.CostVectors` (the per-step cost vectors of every vehicle) and `troop.Sensing` (what
the troop sensed at each pose), as protobuf messages.

Built from descriptors in code (no protoc step), with the names and field numbers of the log
contract, one .proto file each. `chosen` and `vehicle` are fixed32 so that every entry has the
same size and a step's entries can be encoded as one block (`troop.record.mcap.wire`). Flat
repeated fields keep them plottable in Foxglove, e.g. `/vehicles/costs.vehicles[0].composite[5]`
or `/vehicles/sensing.estimates[0].x[3]`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

from troop.log_contract import (
    COST_MESSAGE,
    COST_MESSAGE_FIELDS,
    OBSTACLE_ESTIMATES,
    OBSTACLE_ESTIMATES_FIELDS,
    SENSING_MESSAGE,
    SENSING_MESSAGE_FIELDS,
    TERMS,
    VEHICLE_COSTS,
    VEHICLE_COSTS_FIELDS,
)

FILE_NAME = "troop/CostVectors.proto"
SENSING_FILE_NAME = "troop/Sensing.proto"
_F = descriptor_pb2.FieldDescriptorProto
_FIELD_TYPES = {"chosen": _F.TYPE_FIXED32, "arrived": _F.TYPE_BOOL, "vehicle": _F.TYPE_FIXED32}
_SENSING_FIELD_TYPES: dict[str, dict[str, Any]] = {  # troop.Sensing's fields (label: optional)
    "timestamp": {"type": _F.TYPE_MESSAGE, "type_name": ".google.protobuf.Timestamp"},
    "step": {"type": _F.TYPE_UINT32},
    "n_vehicles": {"type": _F.TYPE_UINT32},
    "n_obstacles": {"type": _F.TYPE_UINT32},
    "in_range": {"type": _F.TYPE_BYTES},
    "known": {"type": _F.TYPE_BYTES},
    "estimates": {
        "type": _F.TYPE_MESSAGE,
        "type_name": f".{OBSTACLE_ESTIMATES}",
        "label": _F.LABEL_REPEATED,
    },
}


def _proto_file(name: str) -> descriptor_pb2.FileDescriptorProto:
    """An empty proto3 file of package `troop` that may use google.protobuf.Timestamp."""
    return descriptor_pb2.FileDescriptorProto(
        name=name,
        package=VEHICLE_COSTS.partition(".")[0],
        syntax="proto3",
        dependency=[timestamp_pb2.DESCRIPTOR.name],
    )


def _file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    vehicle_name = VEHICLE_COSTS.partition(".")[2]
    proto = _proto_file(FILE_NAME)
    vehicle = proto.message_type.add(name=vehicle_name)
    for name, number in VEHICLE_COSTS_FIELDS.items():
        repeated = name in TERMS
        vehicle.field.add(
            name=name,
            number=number,
            type=_F.TYPE_FLOAT if repeated else _FIELD_TYPES[name],
            label=_F.LABEL_REPEATED if repeated else _F.LABEL_OPTIONAL,
        )
    fields = COST_MESSAGE_FIELDS
    costs = proto.message_type.add(name=COST_MESSAGE.partition(".")[2])
    costs.field.add(
        name="timestamp",
        number=fields["timestamp"],
        type=_F.TYPE_MESSAGE,
        type_name=".google.protobuf.Timestamp",
        label=_F.LABEL_OPTIONAL,
    )
    costs.field.add(
        name="step", number=fields["step"], type=_F.TYPE_UINT32, label=_F.LABEL_OPTIONAL
    )
    costs.field.add(
        name="vehicles",
        number=fields["vehicles"],
        type=_F.TYPE_MESSAGE,
        type_name=f".{VEHICLE_COSTS}",
        label=_F.LABEL_REPEATED,
    )
    return proto


def _sensing_file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    """troop.Sensing: a pose's masks and counts, and one troop.ObstacleEstimates entry per cost
    vehicle (its index, then x, y and width of every obstacle: packed doubles)."""
    proto = _proto_file(SENSING_FILE_NAME)
    estimates = proto.message_type.add(name=OBSTACLE_ESTIMATES.partition(".")[2])
    for name, number in OBSTACLE_ESTIMATES_FIELDS.items():
        single = name == "vehicle"
        estimates.field.add(
            name=name,
            number=number,
            type=_F.TYPE_FIXED32 if single else _F.TYPE_DOUBLE,
            label=_F.LABEL_OPTIONAL if single else _F.LABEL_REPEATED,
        )
    sensing = proto.message_type.add(name=SENSING_MESSAGE.partition(".")[2])
    for name, number in SENSING_MESSAGE_FIELDS.items():
        kind = {"label": _F.LABEL_OPTIONAL, **_SENSING_FIELD_TYPES[name]}
        sensing.field.add(name=name, number=number, **kind)
    return proto


def _message_class(
    name: str, file_descriptor: Callable[[], descriptor_pb2.FileDescriptorProto]
) -> type:
    """The message class of `name`, its file added to the default pool on first use."""
    pool = descriptor_pool.Default()
    try:
        descriptor = pool.FindMessageTypeByName(name)
    except KeyError:
        pool.Add(file_descriptor())
        descriptor = pool.FindMessageTypeByName(name)
    return message_factory.GetMessageClass(descriptor)


CostVectors = _message_class(COST_MESSAGE, _file_descriptor)
Sensing = _message_class(SENSING_MESSAGE, _sensing_file_descriptor)
