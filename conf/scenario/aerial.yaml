# Aerial troops (troop.core.space): two groups of drones cross over each other and over balls of
# obstacles at several heights. The contour is N directions of a Fibonacci lattice on the sphere.
name: aerial
dimensions: 3
workspace: {lower: [-15.0, -15.0, 0.0], upper: [15.0, 15.0, 16.0]}
starts: [[-4.5, -12.0, 4.0], [-1.5, -12.0, 4.0], [1.5, -12.0, 12.0], [4.5, -12.0, 12.0]]
goals: [[10.0, 10.0, 12.0], [-10.0, 10.0, 4.0]]   # the groups swap sides and heights
vehicle_goal: [0, 0, 1, 1]
obstacles:
  count: 12
  region: {lower: [-15.0, -9.0, 1.0], upper: [15.0, 8.0, 15.0]}   # the band between them
