# The paper's pseudo-code read as written (Section 4.1, Steps 1-16; troop.core.planners.literal):
# obstacle and goal terms only, Step 10 on consecutive pairs (x_i alone moves `shift`), clamping
# at the start of each step, the one-sided perturbation.
defaults:
  - /literal_planner_schema@_here_   # typed by troop.config.schema.LiteralPlannerConfig
  - escape: none                    # planner/escape=virtual_obstacle or random_walk
  - _self_

n_directions: 72       # N contour points
contour_radius: 1.0    # r
w_obstacle: 1.0        # w1
obstacle_combine: sum  # eq. (12)
obstacle_cutoff: 4.0   # widths; a dropped obstacle is below c_i*exp(-16) on the contour
w_goal: 1.0            # w2
goal_cost: distance
shift: 0.2             # not given in the paper: the largest step of the shipped step_range
perturbation:
  enabled: true
  fraction: 0.1        # deltaincr = 0.1 * incr * rand
  side: one_sided      # deltaangle = 2*pi*rand
