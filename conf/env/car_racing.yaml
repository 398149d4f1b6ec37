# gymnasium's CarRacing-v3 with 5 discrete actions (Box2D, section 6.3.3), as sbrl's subclass whose
# observation is the 96 x 96 frame as 12 x 12 grey-level block averages in [0, 1] (bounds [0, 1]),
# with seeded evaluation starts. Schema: sbrl.config.EnvConf; the id's docstring
# (sbrl.envs.box2d.CarRacingPixelsEnv) is the specification.
defaults:
  - env_schema
  - _self_
id: sbrl/CarRacing-v3
kwargs: {continuous: false}
