# The continuous 1-D marble problem (section 3.3). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
# absorbing_walls: the walls hold the marble, as the equations read (conf/reading/walls_clipped.yaml: they do not).
defaults:
  - env_schema
  - _self_
id: sbrl/Marble-v0
kwargs: {absorbing_walls: true}
