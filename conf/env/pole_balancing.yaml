# Cart-pole with a full 360-degree swing (section 4.2.2). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/PoleBalancing-v0
kwargs: {}
