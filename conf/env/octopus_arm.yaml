# The 10-compartment octopus arm (section 5.3). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/OctopusArm-v0
kwargs: {}
