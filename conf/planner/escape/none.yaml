# No escape from local minima (the default). The values below are every strategy's defaults
# (the other options of this group start from them); with `none` they are not used or logged.
strategy: none
window: 50             # W: the stuck test looks at the last W steps
min_progress: 0.5      # stuck: the goal distance fell by less than this over those W steps
goal_zone: 1.0         # never stuck this near the goal (nor once arrived)
obstacle_weight: 1.0   # virtual_obstacle: c of the peak dropped at the stuck point
obstacle_width: 1.0    # virtual_obstacle: v of that peak
walk_steps: 30         # random_walk: L steps of the walk
max_turn: 0.5          # random_walk: radians each step may turn from the last
