# gymnasium's LunarLander (Box2D, section 6.3.3). Schema: sbrl.config.EnvConf; the id's docstring is the specification.
defaults:
  - env_schema
  - _self_
id: LunarLander-v3
kwargs: {}
