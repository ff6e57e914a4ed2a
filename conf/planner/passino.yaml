# Passino's single-vehicle planner: the largest peak, squared goal distance, symmetric perturbation.
n_directions: 16
contour_radius: 1.0
w_obstacle: 1.0
obstacle_combine: max
obstacle_cutoff: null   # every obstacle, always (exact)
w_goal: 1.0e-4
goal_cost: squared
w_neighbour: 0.0
neighbour_width: 0.5
neighbour_cutoff: 4.0
perturbation:
  enabled: true
  fraction: 0.1
  side: symmetric
