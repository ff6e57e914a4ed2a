# A scalable troop: vehicles, groups and obstacles are overrides, starts and goals come from the seed.
#   python -m troop.run scenario=swarm scenario.layout.n_vehicles=10000 scenario.obstacles.count=8
name: swarm
layout:                      # the workspace (null) is sized to fit the layout
  n_vehicles: 1000           # n_groups and spacing as in config.yaml
max_steps: 2000
