# troop: the primary config. Pick a scenario and a planner; every key is typed by troop.config.
defaults:
  - troop_schema
  - _self_          # first: the scenario values below are the base every scenario option changes
  - planner: paper
  - sensing: full   # before the scenario: a scenario may set sensing (scenario=unknown)
  - scenario: two_groups
  - record: default

seed: 0  # one seed drives every random stream (obstacles, speeds, perturbation, layout)

scenario:  # the values every scenario starts from; each scenario file lists what it changes
  name: custom
  dimensions: 2                # 2: the plane; 3: aerial troops (points [x, y, z], troop.core.space)
  workspace: null              # {lower: [x, y], upper: [x, y]}; null only with a generated layout
  starts: []                   # [[x, y], ...] one per vehicle
  goals: []                    # [[x, y], ...] one per goal
  vehicle_goal: []             # goal index of each vehicle (its group)
  layout:
    n_vehicles: 0              # > 0: generate starts and goals instead of listing them
    n_groups: 4                # goal areas along the top; vehicle i belongs to group i % n_groups
    spacing: 2.0               # between start slots and between goal slots
    kind: shuffled             # shuffled starts (swarm) or crossing flows (crowd)
    goal_spacing: null         # crossing: between goal slots; null: spacing
  step_range: [0.1, 0.2]       # lambda_i ~ U[lo, hi] ("random velocities"); [a, a]: equal speeds
  vehicle_radius: 0.25         # two vehicles touch below two radii
  safe_distance: 0.8           # Step 10: closer pairs are shifted apart; 0 switches it off
  goal_tolerance: 1.0          # arrived within this distance; null: never stop
  core_radius: 1.0             # an obstacle's core: distance to its centre < core_radius * v_i
  max_steps: 1000              # null: ceil(2 * the longest start-goal distance / step_range[0])
  safe_passes: 1               # Step 10's shift repeated (to no pair closer) at most this often
  core_guard: false            # the shift moves vehicles it left inside a core out to its edge
  dt: 0.1                      # sample time T: the log time of step k is k * dt
  clamp_at: end                # clamp into the workspace at the end of a step, or at its start
  obstacles:
    count: 8                   # random obstacles, besides `fixed`
    weight_range: [4.0, 8.0]   # c_i ~ U[lo, hi]
    width_range: [1.0, 2.5]    # v_i ~ U[lo, hi]
    gap: 2.0                   # placement rule: centres at least v_i + v_j + gap apart
    clearance: 1.0             # placement rule: starts and goals at least core + clearance away
    region: null               # where random centres may fall; null: the workspace
    fixed: []                  # hand-placed obstacles {centre: [x, y], weight: c, width: v}
    max_tries: 20000           # placement draws before giving up with a clear error
    motion: static             # static, constant_velocity or random_walk (reflected at the bounds)
    speed_range: [0.0, 0.05]   # distance per step ~ U[lo, hi] (with motion other than static)

hydra:
  job:
    name: run  # the job's log is run.log (the task function lives in troop.app.cli)
  run:
    dir: outputs/runs/${scenario.name}/seed=${seed}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    # named after the sweep's overrides and the config they compose: the same command resumes,
    # another sweep (or the same one after a config file changed) never collides
    dir: outputs/multirun/${troop.sweep_name:}
    subdir: ${troop.job_dirname:${hydra.job.override_dirname}}  # one folder inside the sweep's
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
