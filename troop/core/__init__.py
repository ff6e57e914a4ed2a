"""The core: plain numpy functions and small dataclasses (world, planners, behaviour, loop,
state). No file I/O, no Hydra, Rerun or MCAP."""
