"""The config schema (dataclasses, enums and value rules); the values live in `conf/`."""
