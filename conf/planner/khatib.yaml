# Khatib's (1986) artificial potential field: each vehicle steps lambda_i down the gradient of an
# attractive goal potential plus the FIRAS repulsion of the obstacles and of the other vehicles.
defaults:
  - /khatib_planner_schema@_here_   # typed by troop.config.schema.KhatibPlannerConfig
  - escape: none                    # planner/escape=virtual_obstacle or random_walk
  - _self_

k_att: 1.0              # attractive gain
switch_distance: 2.0    # d*: quadratic within, conic beyond
eta: 0.1                # obstacles' FIRAS gain (hand-tuned on open_field seeds 0..19)
rho_0: 1.5              # influence distance beyond an obstacle's disc
core: 1.0               # obstacle disc radius in widths v_i (the scenario's core_radius)
eta_neighbour: 0.5      # other vehicles' FIRAS gain
rho_0_neighbour: 0.5    # influence distance beyond a vehicle's disc
vehicle_clearance: 0.5  # a vehicle's disc: 2 x vehicle_radius (contact at its edge)
goal_power: 0.0         # Ge & Cui's GNRON factor ||x - g||^n; 0: off
perturbation:
  enabled: false
  fraction: 0.1
  side: symmetric
