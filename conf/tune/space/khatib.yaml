# @package hydra.sweeper.params
# planner=khatib's search space: Khatib's (1986) attractive and FIRAS repulsive potentials. k_att
# stays 1: each vehicle steps lambda_i along the normalised -grad U, so only the gains' ratios
# matter. The perturbation (Steps 13-14) may be switched on, as the paper's planner has it.
planner.switch_distance: interval(0.5, 10.0)           # quadratic within it, conic beyond
planner.eta: tag(log, interval(0.01, 100.0))           # obstacles' repulsive gain
planner.rho_0: interval(0.25, 5.0)                     # obstacles' influence distance
planner.eta_neighbour: tag(log, interval(0.01, 100.0)) # other vehicles' repulsive gain
planner.rho_0_neighbour: interval(0.25, 3.0)           # their influence distance
planner.perturbation.enabled: choice(false, true)     # Steps 13-14 [false]
planner.perturbation.fraction: interval(0.0, 0.5)      # x lambda_i [0.1]
