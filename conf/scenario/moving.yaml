# @package _global_
# two_groups' world with its eight obstacles moving: constant velocities of up to half the slowest
# vehicle's step (step_range[0] = 0.1 per step), headings random, reflected at the workspace bounds.
# Tuned (README, "Scenarios"): w1 = 2 keeps moving vehicles out of the cores of obstacles coming at
# them (planner=paper_moving, picked here unless the command line names a planner); the failures
# left are vehicles parked at their goal, run over while they wait.
defaults:
  - /scenario/two_groups@scenario
  - override /planner: paper_moving
  - _self_

scenario:
  name: moving
  obstacles:
    motion: constant_velocity
    speed_range: [0.0, 0.05]
