# Park & Lee (2003): a stuck vehicle drops a repulsive peak at the stuck point into its own map.
defaults:
  - none
  - _self_

strategy: virtual_obstacle
