# @package _global_
# two_groups' world in an unknown environment: each vehicle senses the obstacles within 4 units
# (eq. 13) and the troop plans with everything it has sensed so far (the paper's common map).
defaults:
  - /scenario/two_groups@scenario
  - _self_

scenario:
  name: unknown
sensing:
  range: 4.0
  memory: shared
