# @package hydra.sweeper.params
# planner=paper_literal's search space: paper's keys without the neighbour term (the pseudo-code
# has none), plus Step 10's fixed shift. w_goal stays 1 (only the weights' ratio matters).
planner.w_obstacle: tag(log, interval(0.1, 10.0))      # w1
planner.n_directions: choice(12, 24, 36, 72)           # N
planner.contour_radius: interval(0.25, 2.0)            # r
planner.perturbation.fraction: interval(0.0, 0.5)      # Steps 13-14, x lambda_i
planner.shift: interval(0.05, 1.0)                     # Step 10: x_i moved this far
