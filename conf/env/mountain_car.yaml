# Mountain car as in chapter 4 (restarts from a random state). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/MountainCar-v0
kwargs: {}
