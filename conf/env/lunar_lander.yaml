# gymnasium's LunarLander-v3 with 4 discrete actions (Box2D, section 6.3.3), as sbrl's subclass with
# state_bounds (its finite observation box) and seeded evaluation starts. Schema: sbrl.config.EnvConf;
# the id's docstring (sbrl.envs.box2d.LunarLanderEnv) is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/LunarLander-v3
kwargs: {}
