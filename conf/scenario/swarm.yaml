# A scalable troop: vehicles, groups and obstacles are overrides, starts and goals come from the seed.
#   python -m troop.run scenario=swarm scenario.layout.n_vehicles=10000 scenario.obstacles.count=8
name: swarm
workspace: null              # sized to fit the layout
layout:
  n_vehicles: 1000
  n_groups: 4                # goal areas along the top; vehicle i belongs to group i % n_groups
  spacing: 2.0               # between start slots and between goal slots
step_range: [0.1, 0.2]
vehicle_radius: 0.25
safe_distance: 0.8
goal_tolerance: 1.0
core_radius: 1.0
max_steps: 2000
dt: 0.1
clamp_at: end
obstacles:
  count: 8
  weight_range: [4.0, 8.0]
  width_range: [1.0, 2.5]
  gap: 2.0
  clearance: 1.0
