# planner=paper_literal tuned by `python -m troop.tune planner=paper_literal hydra.sweeper.n_trials=24`:
# 24 trials (0 failed), TPESampler seed 0, seeds 0..49 on two_groups, open_field;
# best trial 23: objective 0.107299 (success 0.110, mean path ratio 1.1753).
# Written by `python -m troop.tuned /work/wt-tunerun/outputs/tune/paper_literal/2026-12-16_10-51-34`.
defaults:
- paper_literal
- _self_
w_obstacle: 3.2605255382697043
n_directions: 24
contour_radius: 1.8287994183411294
perturbation:
  fraction: 0.4866143102407968
shift: 0.2575147608192986
