# Section 4 of the paper: four vehicles in two groups of two, two goals in the upper quadrants,
# eight random obstacles between them. Tuned so that >= 95 of seeds 0..99 succeed (README).
name: two_groups
workspace: {lower: [-15.0, -15.0], upper: [15.0, 15.0]}
starts: [[-4.5, -12.0], [-1.5, -12.0], [1.5, -12.0], [4.5, -12.0]]
goals: [[-10.0, 10.0], [10.0, 10.0]]   # upper left, upper right
vehicle_goal: [0, 0, 1, 1]             # group 0 to the upper-left goal, group 1 to the upper-right
obstacles:
  region: {lower: [-15.0, -9.0], upper: [15.0, 8.0]}   # the band between starts and goals
