"""troop: the sampled-contour potential-field planner of Sanyal et al. (2012) for troops.

The core (world, planner, behaviour, simulation) is plain numpy; `troop.run` is the Hydra app.
"""
