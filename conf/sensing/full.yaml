# Exact, total knowledge (the paper's experiments, and troop before sensing): every vehicle plans
# with every obstacle at its true position and sees every other vehicle.
range: null            # an obstacle is sensed when its centre is within range; null: always
memory: shared         # none (in range now), own (this vehicle's sightings), shared (the troop's)
neighbour_range: null  # other vehicles are seen within this distance; null: all of them
position_noise: 0.0    # sigma of the Gaussian noise on each sighting's centre
widening: 2.0          # k: a peak of estimated centre is widened to sqrt(v^2 + k sigma_est^2)
