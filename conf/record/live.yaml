# Watch the run live in a Rerun viewer that the run spawns, and keep both files.
defaults:
  - default
  - _self_
viewer: spawn
block_steps: 5
