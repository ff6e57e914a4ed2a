# @package hydra.sweeper.params
# planner=khatib's search space: Khatib's (1986) attractive and FIRAS repulsive potentials.
planner.k_att: tag(log, interval(0.1, 10.0))           # attractive gain
planner.switch_distance: interval(0.5, 10.0)           # quadratic within it, conic beyond
planner.eta: tag(log, interval(0.01, 100.0))           # obstacles' repulsive gain
planner.rho_0: interval(0.25, 5.0)                     # obstacles' influence distance
planner.eta_neighbour: tag(log, interval(0.01, 100.0)) # other vehicles' repulsive gain
planner.rho_0_neighbour: interval(0.25, 3.0)           # their influence distance
