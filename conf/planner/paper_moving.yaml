# The paper's planner with w1 = 2: keeps vehicles out of the cores of obstacles coming at them.
# scenario=moving picks it unless the command line names a planner (README, "Scenarios").
defaults:
  - paper
  - _self_

w_obstacle: 2.0
