# troop: the primary config. Pick a scenario and a planner; every key is typed by troop.config.
defaults:
  - troop_schema
  - planner: paper
  - scenario: two_groups
  - record: default
  - _self_

seed: 0  # one seed drives every random stream (obstacles, speeds, perturbation, layout)

hydra:
  run:
    dir: outputs/runs/${scenario.name}/seed=${seed}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  callbacks:
    refuse_used_run_folder:
      _target_: troop.run.RefuseUsedRunFolder
  job_logging:
    formatters:
      simple:
        format: "%(message)s"
