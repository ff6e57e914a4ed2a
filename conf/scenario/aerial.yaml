# Aerial troops (scenario.dimensions: 3, troop.core.space): two groups of two drones cross each
# other on their way up the workspace, swapping sides and heights, through 24 random balls of
# obstacles at heights 1..15. The contour is N directions of a Fibonacci lattice on the sphere.
name: aerial
dimensions: 3
workspace: {lower: [-15.0, -15.0, 0.0], upper: [15.0, 15.0, 16.0]}
starts: [[-4.5, -12.0, 4.0], [-1.5, -12.0, 4.0], [1.5, -12.0, 12.0], [4.5, -12.0, 12.0]]
goals: [[10.0, 10.0, 12.0], [-10.0, 10.0, 4.0]]   # upper right and high, upper left and low
vehicle_goal: [0, 0, 1, 1]   # the low group to the high goal on the right, the high one to the low
obstacles:
  count: 24                  # three times two_groups' 8 (c in [4, 8], v in [1, 2.5], gap 2)
  region: {lower: [-15.0, -9.0, 1.0], upper: [15.0, 8.0, 15.0]}   # the band between them
