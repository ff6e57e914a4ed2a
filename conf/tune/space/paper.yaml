# @package hydra.sweeper.params
# planner=paper's search space (`python -m troop.tune planner=paper`). w_goal stays 1: the chosen
# direction, the argmin of w1*obstacle + w2*goal + w_neighbour*neighbour, depends only on the
# weights' ratios. (Default in brackets.)
planner.w_obstacle: tag(log, interval(0.1, 10.0))      # w1 [1]
planner.w_neighbour: tag(log, interval(0.1, 10.0))     # other vehicles' peaks [1]
planner.neighbour_width: interval(0.25, 2.0)           # their width [0.5]
planner.n_directions: choice(12, 24, 36, 72)           # N [72]
planner.contour_radius: interval(0.25, 2.0)            # r [1]
planner.perturbation.fraction: interval(0.0, 0.5)      # Steps 13-14, x lambda_i [0.1]
