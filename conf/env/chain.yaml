# The (2b+1)-state chain (section 3.3). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/Chain-v0
kwargs: {}
