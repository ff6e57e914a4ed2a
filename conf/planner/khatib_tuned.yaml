# planner=khatib tuned by `python -m troop.tune planner=khatib hydra.sweeper.n_trials=24`:
# 24 trials (0 failed), TPESampler seed 0, seeds 0..49 on two_groups, open_field;
# best trial 21: objective 0.897375 (success 0.900, mean path ratio 1.1053).
# Written by `python -m troop.tuned /work/wt-tunerun/outputs/tune/khatib/2026-12-16_10-51-34`.
defaults:
- khatib
- _self_
switch_distance: 3.102581793824691
eta: 0.13111970066934864
rho_0: 4.659443501499881
eta_neighbour: 0.33622218467515763
rho_0_neighbour: 0.7385294000211353
perturbation:
  enabled: true
  fraction: 0.11156825953151564
