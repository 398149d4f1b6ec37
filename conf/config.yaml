# The root config of every job. An experiment (conf/experiment/<figure>.yaml) fills it in:
#   python -m sbrl experiment=fig_3_1                    one job (the default arm, seed 0)
#   python -m sbrl -m experiment=fig_3_1                 the figure's sweep (arms x seeds)
#   python -m sbrl experiment=fig_3_1 profile=smoke      tiny counts, same code path
# Groups: fa/ (function approximators), data/, env/, agent/, exploration/, arm/ (the compared
# methods of each figure), experiment/ (one per figure or table), reading/ (the readings of
# ambiguous sentences of the text: primary, or one alternative; each experiment's sweep runs
# the readings that can change its claims), hydra/launcher/.
defaults:
  - base_config
  - _self_
  - data: null
  - env: null
  - fa: null
  - agent: null
  - exploration: null
  - evaluation: null
  - practice: null   # chapter 6's practice stage (conf/practice/), at agent.practice of an fRVM-RL arm
  - arm: null
  - experiment: null
  - study: null      # a study of an unreported setting (conf/study/): an experiment's sweep over it
  - reading: primary
  - override hydra/job_logging: sbrl

seed: 0
profile: paper   # paper = the dissertation's scale; smoke = tiny counts for tests and CI
force: false     # true: re-run jobs whose run with the same config already FINISHED

hydra:
  run:
    dir: ${sbrl_root:}/outputs/runs/${now:%Y-%m-%d_%H-%M-%S}_${hydra.job.override_dirname}
  sweep:
    dir: ${sbrl_root:}/outputs/sweeps/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [experiment, profile, force]
  # The terminal: one line per job (start, finish, skip, failure) and warnings; the jobs'
  # INFO detail goes to their log files (conf/hydra/job_logging/sbrl.yaml). SBRL_VERBOSE=1
  # (an environment variable: SBRL_VERBOSE=1 python -m sbrl ...) shows it on the terminal.
  # Hydra's own per-job launch lines are left out: sbrl's job lines name each job.
  hydra_logging:
    loggers:
      hydra._internal.core_plugins.basic_launcher: {level: WARNING}
      hydra_plugins.hydra_joblib_launcher._core: {level: WARNING}
  callbacks:
    # before a sweep's jobs start: the experiment, the reaping of killed runs, the sweep's
    # state for its jobs (number of jobs, FINISHED configs); Ctrl-C of a joblib sweep
    mlflow:
      _target_: sbrl.tracking.SweepCallback
