# troop: the primary config. Pick a scenario and a planner; every key is typed by troop.config.
defaults:
  - troop_schema
  - planner: paper
  - scenario: two_groups
  - record: default
  - _self_

seed: 0  # one seed drives every random stream (obstacles, speeds, perturbation, layout)

hydra:
  job:
    name: run  # the job's log is run.log (the task function lives in troop.app.cli)
  run:
    dir: outputs/runs/${scenario.name}/seed=${seed}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    # named after the sweep's overrides: the same command resumes, another sweep never collides
    dir: outputs/multirun/${troop.sweep_name:}
    subdir: ${hydra.job.override_dirname}
  callbacks:
    checks:  # a single run is checked before Hydra makes its folder
      _target_: troop.app.preflight.RunChecks
    sweep:
      _target_: troop.app.sweep.SweepCallbacks
  job_logging:
    formatters:
      simple:
        format: "%(message)s"
    loggers:
      troop.job:  # a sweep job's own lines go to its run.log, not to the terminal
        handlers: [file]
        propagate: false
  hydra_logging:
    root:
      level: WARNING  # no per-job "#k : overrides" lines; the sweep prints its progress
