# A scalable troop: vehicles, groups and obstacles are overrides, starts and goals come from the seed.
#   python -m troop.run scenario=swarm scenario.layout.n_vehicles=10000 scenario.obstacles.count=8
defaults:
  - /base/scenario@_here_
  - _self_

name: swarm
workspace: null              # sized to fit the layout
layout:
  n_vehicles: 1000
  n_groups: 4                # goal areas along the top; vehicle i belongs to group i % n_groups
  spacing: 2.0               # between start slots and between goal slots
max_steps: 2000
