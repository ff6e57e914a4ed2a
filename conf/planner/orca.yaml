# ORCA (van den Berg et al. 2011) through RVO2 (pyrvo): each vehicle heads for its goal at its step
# lambda_i per step and ORCA changes that velocity as little as keeps it clear of the others and
# of the obstacles (discs of the core's radius) for the time horizons. The reactive-avoidance
# reference known from IR-SIM. Defaults of RVO2's Blocks example, where obstacles are.
defaults:
  - /orca_planner_schema@_here_   # typed by troop.config.schema.OrcaPlannerConfig
  - escape: none                  # planner/escape=virtual_obstacle or random_walk
  - _self_

radius: 0.4                   # half the scenarios' safe_distance: ORCA itself keeps it
neighbour_distance: 15.0      # RVO2's examples
max_neighbours: 10            # RVO2's examples
time_horizon: 5.0             # s (RVO2's Blocks example)
time_horizon_obstacles: 5.0   # s (RVO2's Blocks example)
core: 1.0                     # obstacle disc radius in widths v_i (the scenario's core_radius)
obstacle_sides: 16            # each obstacle a 16-gon around its disc
perturbation:
  enabled: false              # ORCA is deterministic; Steps 13-14 can be switched on
  fraction: 0.1
  side: one_sided
