"""`run.mcap`: the log (the source of truth), protobuf with Foxglove schemas."""
