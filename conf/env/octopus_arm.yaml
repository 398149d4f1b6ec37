# The 10-compartment octopus arm (section 5.3). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/OctopusArm-v0
kwargs:
  # the arm's axis at rest (U[i] = (i, 1), L[i] = (i, 0): the RL-Competition pose); the
  # reading arm_centred puts it at 0
  axis_y: 0.5
