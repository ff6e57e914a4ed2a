# Record nothing (timing studies, quick checks): only timing.json and the printed summary.
defaults:
  - default
  - _self_
mcap: false
rrd: false
metrics: false
