"""`troop.CostVectors`: the per-step cost vectors of every vehicle, as a protobuf message.

Built from a descriptor in code (no protoc step). `chosen` is fixed32 so that every entry has the
same size and a step's entries can be encoded as one block (`troop.record.wire`). Flat repeated
fields keep it plottable in Foxglove, e.g. `/vehicles/costs.vehicles[0].composite[5]`.
"""

from __future__ import annotations

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

FILE_NAME = "troop/CostVectors.proto"
_F = descriptor_pb2.FieldDescriptorProto


def _file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    proto = descriptor_pb2.FileDescriptorProto(
        name=FILE_NAME,
        package="troop",
        syntax="proto3",
        dependency=[timestamp_pb2.DESCRIPTOR.name],
    )
    vehicle = proto.message_type.add(name="VehicleCosts")
    for number, name in enumerate(("goal", "obstacle", "neighbour", "composite"), start=1):
        vehicle.field.add(name=name, number=number, type=_F.TYPE_FLOAT, label=_F.LABEL_REPEATED)
    vehicle.field.add(name="chosen", number=5, type=_F.TYPE_FIXED32, label=_F.LABEL_OPTIONAL)
    vehicle.field.add(name="arrived", number=6, type=_F.TYPE_BOOL, label=_F.LABEL_OPTIONAL)
    vehicle.field.add(name="vehicle", number=7, type=_F.TYPE_FIXED32, label=_F.LABEL_OPTIONAL)
    costs = proto.message_type.add(name="CostVectors")
    costs.field.add(
        name="timestamp",
        number=1,
        type=_F.TYPE_MESSAGE,
        type_name=".google.protobuf.Timestamp",
        label=_F.LABEL_OPTIONAL,
    )
    costs.field.add(name="step", number=2, type=_F.TYPE_UINT32, label=_F.LABEL_OPTIONAL)
    costs.field.add(
        name="vehicles",
        number=3,
        type=_F.TYPE_MESSAGE,
        type_name=".troop.VehicleCosts",
        label=_F.LABEL_REPEATED,
    )
    return proto


def _message_class() -> type:
    pool = descriptor_pool.Default()
    try:
        descriptor = pool.FindMessageTypeByName("troop.CostVectors")
    except KeyError:
        pool.Add(_file_descriptor())
        descriptor = pool.FindMessageTypeByName("troop.CostVectors")
    return message_factory.GetMessageClass(descriptor)


CostVectors = _message_class()
