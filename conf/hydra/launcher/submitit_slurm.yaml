# Hydra's submitit launcher on a Slurm cluster, with troop's defaults for its jobs (README "Slurm").
# Hydra merges it onto the plugin's SlurmQueueConf of the same name: every key is typed.

timeout_min: 60          # a job's time limit (Slurm --time); two_groups takes seconds
cpus_per_task: 1         # troop's core is single-threaded (BLAS on one thread)
mem_gb: null             # null: troop's memory estimate of the sweep's job, rounded up (budget)
partition: null          # your cluster's partition (sinfo); null: its default
array_parallelism: 64    # jobs of the sweep's array running at once (Slurm --array=...%64)
signal_delay_s: 120      # Slurm sends USR2 this long before the time limit (submitit's requeue)
max_num_timeout: 0       # requeues after a timeout (0: a timed-out job is left incomplete)
