# Passino's single-vehicle planner: the paper's sampled contour with the largest peak, the squared
# goal distance, a symmetric perturbation, 16 directions and no neighbour term.
defaults:
  - paper
  - _self_

n_directions: 16
obstacle_combine: max
obstacle_cutoff: null   # every obstacle, always (exact)
w_goal: 1.0e-4
goal_cost: squared
w_neighbour: 0.0
perturbation:
  side: symmetric
