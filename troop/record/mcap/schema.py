"""`troop.CostVectors`: the per-step cost vectors of every vehicle, as a protobuf message.

Built from a descriptor in code (no protoc step), with the names and field numbers of the log
contract. `chosen` is fixed32 so that every entry has the same size and a step's entries can be
encoded as one block (`troop.record.mcap.wire`). Flat repeated fields keep it plottable in
Foxglove, e.g. `/vehicles/costs.vehicles[0].composite[5]`.
"""

from __future__ import annotations

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

from troop.log_contract import (
    COST_MESSAGE,
    COST_MESSAGE_FIELDS,
    TERMS,
    VEHICLE_COSTS,
    VEHICLE_COSTS_FIELDS,
)

FILE_NAME = "troop/CostVectors.proto"
_F = descriptor_pb2.FieldDescriptorProto
_FIELD_TYPES = {"chosen": _F.TYPE_FIXED32, "arrived": _F.TYPE_BOOL, "vehicle": _F.TYPE_FIXED32}


def _file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    package, _, vehicle_name = VEHICLE_COSTS.partition(".")
    proto = descriptor_pb2.FileDescriptorProto(
        name=FILE_NAME,
        package=package,
        syntax="proto3",
        dependency=[timestamp_pb2.DESCRIPTOR.name],
    )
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


def _message_class() -> type:
    pool = descriptor_pool.Default()
    try:
        descriptor = pool.FindMessageTypeByName(COST_MESSAGE)
    except KeyError:
        pool.Add(_file_descriptor())
        descriptor = pool.FindMessageTypeByName(COST_MESSAGE)
    return message_factory.GetMessageClass(descriptor)


CostVectors = _message_class()
