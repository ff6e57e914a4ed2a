# @package hydra.sweeper.params
# planner=orca's search space: RVO2's agent parameters (pyrvo).
planner.radius: interval(0.25, 1.0)                    # the radius ORCA keeps clear
planner.neighbour_distance: interval(1.0, 10.0)        # neighbours considered within it
planner.time_horizon: interval(0.5, 10.0)              # towards other agents
planner.time_horizon_obstacles: interval(0.5, 10.0)    # towards obstacles
