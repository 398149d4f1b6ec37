# @package _global_
# The marble's walls (fig-3.4): "x_{t+1} = x_t + v_t dt if -5 < s_t < 5, -5 if s_t < -5, 5 if
# s_t > 5; v_{t+1} = v_t + (2 a_t - f_r v_t) dt if -5 < s_t < 5, 0 otherwise". Primary: as the
# equations read, a marble at a wall (s_t not inside (-5, 5)) stays there with v = 0
# (absorbing walls). This reading: the wall clips x to +-5 and sets v = 0, and the next push
# can move the marble away (env.kwargs.absorbing_walls false).
reading: walls_clipped
reading_when: {env.id: sbrl/Marble-v0}
reading_sets: {env.kwargs.absorbing_walls: false}
