# @package _global_
# The paper's setting without the placement rules that buy two_groups' success rate: obstacles
# anywhere in the workspace (no band), no minimum gap between them, only never over a start or a
# goal (clearance 0: outside their cores). The honest baseline for local minima.
defaults:
  - /scenario/two_groups@scenario
  - _self_

scenario:
  name: open_field
  obstacles:
    region: null
    gap: null          # no rule between obstacles: they may overlap
    clearance: 0.0
