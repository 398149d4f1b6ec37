# The continuous 1-D marble problem (section 3.3). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/Marble-v0
kwargs: {}
