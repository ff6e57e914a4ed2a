# @package _global_
# Passino's "Vehicle guidance for obstacle avoidance example" (version 1/25/01), exactly.
defaults:
  - override /planner: passino
  - _self_

scenario:
  name: passino
  workspace: {lower: [0.0, 0.0], upper: [30.0, 30.0]}
  starts: [[5.0, 5.0]]
  goals: [[25.0, 25.0]]
  vehicle_goal: [0]
  step_range: [0.1, 0.1]     # lambda = 0.1
  safe_distance: 0.0
  goal_tolerance: null       # no goal stop: always max_steps
  max_steps: 500
  clamp_at: start            # the position is clipped at the start of every step
  obstacles:
    count: 0
    fixed:                   # exp(-0.8 d^2): c = 1, v^2 = 1/0.8
      - {centre: [20.0, 15.0], weight: 1.0, width: 1.118033988749895}
      - {centre: [8.0, 10.0], weight: 1.0, width: 1.118033988749895}
      - {centre: [10.0, 10.0], weight: 1.0, width: 1.118033988749895}
      - {centre: [12.0, 10.0], weight: 1.0, width: 1.118033988749895}
      - {centre: [24.0, 20.0], weight: 1.0, width: 1.118033988749895}
      - {centre: [18.0, 20.0], weight: 1.0, width: 1.118033988749895}
