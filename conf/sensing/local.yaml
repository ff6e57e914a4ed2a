# Eq. (13): each vehicle senses the obstacles whose centre is within `range`; the troop pools what
# it has sensed into one map (the paper's common map, built from sensory data).
defaults:
  - full
  - _self_

range: 4.0
memory: shared
