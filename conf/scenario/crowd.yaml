# @package _global_
# A large troop whose flows cross: neighbouring groups swap columns on their way up, every goal area
# is sized for its group and max_steps is derived from the longest start-goal distance.
#   python -m troop.run scenario=crowd scenario.layout.n_vehicles=10000
defaults:
  - override /planner/escape: random_walk  # head-on pairs at the goal rows stall without it

scenario:
  name: crowd
  layout:                      # the workspace (null) is sized to fit the layout
    n_vehicles: 1000
    n_groups: 8
    kind: crossing             # group i starts in column i, parks in column i xor 1
    goal_spacing: 3.0          # parked neighbours >= 2 apart: a vehicle passes between them
  goal_tolerance: 0.5          # within half a vehicle's width of its slot
  max_steps: null              # ceil(2 * longest start-goal distance / step_range[0])
  safe_passes: 20              # Step 10 repeated until no pair is closer than safe_distance
  core_guard: true             # ... and every pass leaves no vehicle inside an obstacle's core
  obstacles:                   # in the crossing band (region null)
    weight_range: [8.0, 16.0]
    clearance: 3.0
