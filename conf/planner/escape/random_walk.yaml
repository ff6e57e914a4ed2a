# Barraquand & Latombe (1991): a stuck vehicle follows a bounded random walk of L steps.
defaults:
  - none
  - _self_

strategy: random_walk
