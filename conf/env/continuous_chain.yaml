# The chain with a continuous jump of Figure 5.2 (sbrl's problem: the text does not describe its
# own). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/ContinuousChain-v0
kwargs: {}
