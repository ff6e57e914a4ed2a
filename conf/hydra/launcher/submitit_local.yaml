# Hydra's submitit launcher running the same jobs as local processes (no Slurm needed), with
# troop's defaults (README "Slurm"). Typed by the plugin's LocalQueueConf.

timeout_min: 60
cpus_per_task: 1
mem_gb: null
