# The two-state problem (section 3.3). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/TwoState-v0
kwargs: {}
