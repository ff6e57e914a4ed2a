# Section 4 of the paper: four vehicles in two groups of two, two goals in the upper quadrants,
# eight random obstacles between them. Tuned so that >= 95 of seeds 0..99 succeed (README).
name: two_groups
workspace: {lower: [-15.0, -15.0], upper: [15.0, 15.0]}
starts: [[-4.5, -12.0], [-1.5, -12.0], [1.5, -12.0], [4.5, -12.0]]
goals: [[-10.0, 10.0], [10.0, 10.0]]   # upper left, upper right
vehicle_goal: [0, 0, 1, 1]             # group 0 to the upper-left goal, group 1 to the upper-right
step_range: [0.1, 0.2]                 # lambda_i ~ U[0.1, 0.2] ("random velocities")
vehicle_radius: 0.25
safe_distance: 0.8
goal_tolerance: 1.0
core_radius: 1.0                       # core: distance to a centre < 1.0 * v_i
max_steps: 1000
dt: 0.1
clamp_at: end
obstacles:
  count: 8
  weight_range: [4.0, 8.0]             # c_i
  width_range: [1.0, 2.5]              # v_i
  gap: 2.0                             # centre distance >= v_i + v_j + 2
  clearance: 1.0
  region: {lower: [-15.0, -9.0], upper: [15.0, 8.0]}
