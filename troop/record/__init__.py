"""Recorders: the interface (`recorder`) and one package per output format (`mcap`, `rerun`).

Recorders import the core's types, never the app."""
