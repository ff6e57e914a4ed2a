# planner=orca tuned by `python -m troop.tune planner=orca`:
# 24 trials (0 failed), TPESampler seed 0, seeds 0..49 on two_groups, open_field;
# best trial 18: objective 0.867466 (success 0.870, mean path ratio 1.0278).
# Written by `python -m troop.tuned /work/wt-tunerun2/outputs/tune/orca/2026-12-16_11-00-41`.
defaults:
- orca
- _self_
radius: 0.36515444400793146
neighbour_distance: 1.4728117995281709
time_horizon: 7.937000968662712
time_horizon_obstacles: 4.482780472266274
