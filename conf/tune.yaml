# troop's tuning (`python -m troop.tune planner=NAME`): Hydra's Optuna sweeper searches the
# planner's space (tune/space/NAME); every trial runs tune.seeds on each of tune.scenarios in
# memory and returns the objective (troop.core.objective: success rate, then mean path ratio).
defaults:
  - config                      # every key of `python -m troop.run`
  - tuning_schema               # + the `tune` keys (troop.config.tuning.TuningConfig)
  - tune/space: ${planner}      # the search space of the planner being tuned
  - override hydra/sweeper: optuna
  - _self_

tune:
  seeds: {first: 0, count: 50}       # seeds 0..49; the evaluation's 100..199 are never tuned on
  scenarios: [two_groups, open_field]

hydra:
  sweeper:
    sampler:                    # TPE (the sweeper's default sampler)
      seed: 0                   # the same seed, the same trials
    direction: maximize
    n_trials: 24                # the same budget for every planner (README, "Fair tuning")
    n_jobs: 1                   # one trial at a time, in this process: deterministic
    # A trial whose values break a rule returns no number (None): the sweeper records a failed
    # trial and goes on. A trial that raises (a bug) is re-raised: the tuning stops there.
    max_failure_rate: 0.0
  sweep:
    dir: outputs/tune/${hydra:runtime.choices.planner}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}    # one folder per trial: its .hydra/ and trial.json
  job:
    name: tune
  callbacks:
    sweep:                      # instead of the run sweeps' bookkeeping (troop.app.sweep)
      _target_: troop.app.tune.TuningCallbacks
  hydra_logging:
    loggers:
      hydra_plugins.hydra_optuna_sweeper._impl:
        level: CRITICAL         # its warnings repeat the trial's own line
