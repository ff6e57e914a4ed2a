# The paper's planner (Section 4): sum of Gaussians, Euclidean goal distance, one-sided perturbation.
defaults:
  - /contour_planner_schema@_here_   # typed by troop.config.schema.ContourPlannerConfig
  - escape: none                     # planner/escape=virtual_obstacle or random_walk
  - _self_

n_directions: 72       # N contour points
contour_radius: 1.0    # r
w_obstacle: 1.0        # w1
obstacle_combine: sum  # eq. (12)
obstacle_cutoff: 4.0   # widths; a dropped obstacle is below c_i*exp(-16) on the contour
w_goal: 1.0            # w2
goal_cost: distance
w_neighbour: 1.0       # other vehicles as peaks at their predicted positions
neighbour_width: 0.5
neighbour_cutoff: 4.0  # widths; a dropped peak is below exp(-16) everywhere on the contour
precision: float64     # float32: goal and obstacle terms and their sum in single precision (faster)
perturbation:
  enabled: true
  fraction: 0.1        # deltaincr = 0.1 * incr * rand
  side: one_sided      # deltaangle = 2*pi*rand
