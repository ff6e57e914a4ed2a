# @package _global_
# two_groups' world with its eight obstacles moving: constant velocities of up to half the slowest
# vehicle's step (step_range[0] = 0.1 per step), headings random, reflected at the workspace bounds.
defaults:
  - /scenario/two_groups@scenario
  - _self_

scenario:
  name: moving
  obstacles:
    motion: constant_velocity
    speed_range: [0.0, 0.05]
