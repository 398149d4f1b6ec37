"""Cart-pole with a full 360° swing, as in chapters 4 and 6 (``sbrl/PoleBalancing-v0``)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbrl.envs._common import as_state, option
from sbrl.envs._render import Canvas

#: Action index -> horizontal force on the cart in newtons (push left, none, push right).
FORCES = (-10.0, 0.0, 10.0)
GRAVITY = 9.8  # m/s^2
CART_MASS = 1.0  # kg
POLE_MASS = 0.1  # kg
HALF_LENGTH = 0.5  # m, pivot to the pole's centre of mass
TAU = 0.02  # s, one Euler step
CART_FRICTION = 0.00005  # mu_c, coefficient of the cart on the track
POLE_FRICTION = 0.005  # mu_p, coefficient of the pole on the cart
TRACK_LIMIT = 2.4  # m, the ends of the track at x = ±2.4
#: Rewarded while |θ - π| < π/3 (section 4.2.2).
REWARD_HALF_ANGLE = math.pi / 3.0
#: Normalisation bounds for the two velocities (not hard limits; see the class docstring).
X_DOT_BOUND = 6.0  # m/s
THETA_DOT_BOUND = 12.0  # rad/s
#: Half-width of the uniform start noise around (0, 0, π, 0).
START_NOISE = 0.05


def pole_derivatives(x_dot: float, theta: float, theta_dot: float, force: float) -> tuple[float, float]:
    """(ẍ, θ̈) of Barto, Sutton & Anderson (1983) with friction, for θ = π upright.

    With φ = θ - π the angle from upright (positive = leaning towards +x), M = m_c + m_p::

        φ̈ = [g sin φ + cos φ (-F - m_p l φ̇² sin φ + μ_c sgn ẋ) / M - μ_p φ̇ / (m_p l)]
             / [l (4/3 - m_p cos² φ / M)]
        ẍ = [F + m_p l (φ̇² sin φ - φ̈ cos φ) - μ_c sgn ẋ] / M

    and θ̈ = φ̈, θ̇ = φ̇.
    """
    total_mass = CART_MASS + POLE_MASS
    ml = POLE_MASS * HALF_LENGTH
    phi = theta - math.pi
    sin_p, cos_p = math.sin(phi), math.cos(phi)
    sgn = (x_dot > 0.0) - (x_dot < 0.0)
    temp = (-force - ml * theta_dot * theta_dot * sin_p + CART_FRICTION * sgn) / total_mass
    theta_acc = (GRAVITY * sin_p + cos_p * temp - POLE_FRICTION * theta_dot / ml) / (
        HALF_LENGTH * (4.0 / 3.0 - POLE_MASS * cos_p * cos_p / total_mass)
    )
    x_acc = (force + ml * (theta_dot * theta_dot * sin_p - theta_acc * cos_p) - CART_FRICTION * sgn) / total_mass
    return x_acc, theta_acc


class PoleBalancingEnv(gym.Env):
    """Pole balancing with a full swing of the pole, Lee (2017) sections 4.2.2 and 6.3.2.

    State (x, ẋ, θ, θ̇): cart position and velocity, pole angle and angular velocity, with
    **θ = π upright** and θ = 0 hanging down; θ is kept in [0, 2π) and the pole may swing
    through the full circle.

    Spaces
        observation ``Box([-2.4, -inf, 0, -inf], [2.4, inf, 2π, inf], float64)``.
        action ``Discrete(3)``: index 0, 1, 2 -> force -10, 0, +10 N (``FORCES``).

    Dynamics: Barto, Sutton & Anderson's (1983) cart-pole equations with cart and pole friction
    (:func:`pole_derivatives`, written for φ = θ - π), one explicit Euler step of τ = 0.02 s::

        x' = x + τ ẋ,   ẋ' = ẋ + τ ẍ,   θ' = (θ + τ θ̇) mod 2π,   θ̇' = θ̇ + τ θ̈

    Explicit Euler (positions advance with the old velocities, as in Sutton's pole.c and
    gymnasium's CartPole) slowly pumps energy into free swings: a pole hanging 0.1 rad off the
    bottom with no push swings ~0.15 rad after 300 steps and ~0.45 rad after 1000.  That is
    the model, kept.

    Constants (Anderson's cart-pole, see the module constants): cart 1.0 kg, pole 0.1 kg,
    half-length 0.5 m, g = 9.8 m/s², μ_c = 0.00005, μ_p = 0.005, |F| = 10 N.
    Track ends: if a step carries the cart past an end (|x'| > 2.4) it stops there: x' = ±2.4
    and ẋ' = 0 (not a failure).  The test is strict so that a cart resting at x = ±2.4 can be
    pushed back (with ">=" it could never leave the end again).

    Reward ``1 if |θ' - π| < π/3 else 0`` on the state reached, so a policy that balances for
    the whole episode averages 1.0.

    Termination: never -- the pole is not "dropped", it may fall and be swung up again.
    Truncation: registered ``max_episode_steps=1000`` (the dissertation's 1000-step
    evaluation episodes and minibatches, Figure 4.7).

    What differs from gymnasium's ``CartPole-v1``: θ = π is upright and wraps over the full
    circle, three actions including zero force, friction terms, no termination on angle or
    position (the cart stays on the track with zero velocity at the ends), reward only near
    upright.

    Start state: the dissertation does not give it; the task is to *keep* the pole upright
    (Figure 4.7 starts at the centre, upright), so ``reset()`` draws x, ẋ, θ̇ ~ U(-0.05, 0.05)
    and θ ~ π + U(-0.05, 0.05) (gymnasium's CartPole noise, around upright).
    ``reset(options={"start_state": (x, ẋ, θ, θ̇)})`` or the ``start_state`` kwarg fixes it.

    Rendering: ``render_mode="rgb_array"`` draws the track, the cart and the pole (600 x 400 px).

    Attributes
        ``state_bounds``: finite normalisation bounds for the RBF kernels,
        low = (-2.4, -6, 0, -12), high = (2.4, 6, 2π, 12).  x and θ are hard bounds; |ẋ| <= 6 m/s
        and |θ̇| <= 12 rad/s cover what uniformly random actions reach (at most about 5.4 m/s
        and 11.7 rad/s over 30 episodes of 1000 steps; a pole falling from upright passes the
        bottom at about 7.8 rad/s) but are not enforced: sustained one-way pushing can exceed
        them.
        ``forces`` = (-10.0, 0.0, 10.0).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    forces = FORCES

    def __init__(
        self,
        start_state: tuple[float, float, float, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        two_pi = 2.0 * math.pi
        self.observation_space = spaces.Box(
            np.array([-TRACK_LIMIT, -np.inf, 0.0, -np.inf]),
            np.array([TRACK_LIMIT, np.inf, two_pi, np.inf]),
            dtype=np.float64,
        )
        self.action_space = spaces.Discrete(3)
        self.state_bounds = (
            np.array([-TRACK_LIMIT, -X_DOT_BOUND, 0.0, -THETA_DOT_BOUND]),
            np.array([TRACK_LIMIT, X_DOT_BOUND, two_pi, THETA_DOT_BOUND]),
        )
        self._start_box = (self.observation_space.low, self.observation_space.high)
        self.start_state = (
            None if start_state is None else as_state(start_state, *self._start_box, "start_state")
        )
        self.state = np.array([0.0, 0.0, math.pi, 0.0])
        self._last_action = 1

    @staticmethod
    def next_state(state: np.ndarray, force: float) -> np.ndarray:
        """One Euler step of τ = 0.02 s from (x, ẋ, θ, θ̇) under ``force`` newtons."""
        x, x_dot, theta, theta_dot = (float(s) for s in state)
        x_acc, theta_acc = pole_derivatives(x_dot, theta, theta_dot, force)
        x = x + TAU * x_dot
        x_dot = x_dot + TAU * x_acc
        theta = (theta + TAU * theta_dot) % (2.0 * math.pi)
        theta_dot = theta_dot + TAU * theta_acc
        if x < -TRACK_LIMIT or x > TRACK_LIMIT:  # strict: a cart resting at an end can leave
            x = min(max(x, -TRACK_LIMIT), TRACK_LIMIT)
            x_dot = 0.0
        return np.array([x, x_dot, theta, theta_dot])

    @staticmethod
    def reward_of(state: np.ndarray) -> float:
        """1 if |θ - π| < π/3 else 0."""
        return 1.0 if abs(float(state[2]) - math.pi) < REWARD_HALF_ANGLE else 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = option(options, "start_state", self.start_state)
        if start is None:
            noise = self.np_random.uniform(-START_NOISE, START_NOISE, size=4)
            self.state = np.array([0.0, 0.0, math.pi, 0.0]) + noise
        else:
            self.state = as_state(start, *self._start_box, "start_state")
        self._last_action = 1
        return self.state.copy(), {}

    def step(self, action):
        j = int(action)
        if not 0 <= j < 3:
            raise ValueError(f"action must be 0, 1 or 2, got {action!r}")
        self._last_action = j
        self.state = self.next_state(self.state, FORCES[j])
        return self.state.copy(), self.reward_of(self.state), False, False, {}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        cv = Canvas(600, 400, (-3.0, 3.0), (-1.5, 2.5), background=(245, 245, 245))
        cv.line((-TRACK_LIMIT, 0.0), (TRACK_LIMIT, 0.0), (80, 80, 80), 3.0)
        for end in (-TRACK_LIMIT, TRACK_LIMIT):
            cv.line((end, -0.15), (end, 0.15), (80, 80, 80), 3.0)
        # upright reward zone: a faint wedge of ±60° above the pivot
        x, _, theta, _ = (float(s) for s in self.state)
        reach = 2.0 * HALF_LENGTH
        wedge = [(x, 0.1)] + [
            (x + reach * math.sin(a), 0.1 + reach * math.cos(a))
            for a in np.linspace(-REWARD_HALF_ANGLE, REWARD_HALF_ANGLE, 16)
        ]
        cv.fill_polygon(wedge, (220, 240, 220))
        color = {0: (200, 60, 60), 1: (90, 90, 90), 2: (60, 110, 200)}[self._last_action]
        cv.fill_rect(x - 0.25, -0.05, x + 0.25, 0.2, color)
        phi = theta - math.pi
        tip = (x + reach * math.sin(phi), 0.1 + reach * math.cos(phi))
        cv.line((x, 0.1), tip, (170, 120, 60), 8.0)
        cv.disc((x, 0.1), 5.0, (30, 30, 30))
        return cv.frame()
