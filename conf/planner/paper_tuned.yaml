# planner=paper tuned by `python -m troop.tune planner=paper hydra.sweeper.n_trials=24`:
# 24 trials (0 failed), TPESampler seed 0, seeds 0..49 on two_groups, open_field;
# best trial 22: objective 0.937444 (success 0.940, mean path ratio 1.0455).
# Written by `python -m troop.tuned /work/wt-tunerun/outputs/tune/paper/2026-12-16_10-51-33`.
defaults:
- paper
- _self_
w_obstacle: 0.8478678930749342
w_neighbour: 1.1391804270652575
neighbour_width: 0.6940371729822202
n_directions: 72
contour_radius: 1.0589323999917213
perturbation:
  fraction: 0.01733015485061979
