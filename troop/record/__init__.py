"""Recorders: one module per output format, all fed through `troop.recorder.Recorder`."""
