"""The 10-compartment octopus arm of chapter 5 (``sbrl/OctopusArm-v0``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbrl.envs._common import option
from sbrl.envs._render import Canvas
from sbrl.envs.octopus_physics import compartment_areas, goal_touched, octopus_step

# ---- the model's constants: the RL-Competition 2009 octopus settings.xml ----------------------
N_COMPARTMENTS = 10
#: Node-pair masses, base (i = 0) to tip (i = 10), to the ten digits of the settings file.  They
#: look like 1 / (1 + 0.01 i) with the leading digit lowered by 0.1 from i = 6 on (and by 0.2
#: at i = 10); they are kept exactly as published.  The digits matter: the model is chaotic,
#: and masses rounded to six digits move the node positions by ~1e-3 within two steps and by
#: ~4e-2 within 60 (against trajectories of the competition's simulator).
NODE_PAIR_MASSES = (
    1.0, 0.9900990099, 0.9803921569, 0.9708737864, 0.9615384615, 0.9523809524,
    0.8433962264, 0.8345794393, 0.8259259259, 0.8174311927, 0.7090909091,
)
PRESSURE = 10.0  # constant-area pressure gain
GRAVITY = 0.01  # g; gravity (0, -g m) everywhere, buoyancy (0, +g m) below the surface
SURFACE_LEVEL = 5.0  # the water surface y = 5
MUSCLE_ACTIVE = 0.1  # active muscle stiffness
MUSCLE_PASSIVE = 0.05  # passive muscle stiffness
MUSCLE_MIN_LENGTH = 0.4  # normalised length below which a muscle exerts no elastic force
MUSCLE_DAMPING = -0.3  # muscle damping (negative, sign as published)
FRICTION_TANGENTIAL = 0.2  # drag coefficient along the arm axis
FRICTION_PERPENDICULAR = 1.0  # drag coefficient across the arm axis
#: Integration: classical RK4 with h = 0.2, 25 substeps = one environment step of duration 5.
RK4_H = 0.2
RK4_SUBSTEPS = 25
# ---- the task (section 5.3) --------------------------------------------------------------------
STEP_REWARD = -0.01
GOAL_REWARD = 10.0
DEFAULT_GOALS = ((4.0, 2.0),)
#: The arm's axis at rest: the line y = 0.5 that U[i] = (i, 1) and L[i] = (i, 0) straddle, as
#: in the RL-Competition model (``axis_y`` of the env; the reading ``arm_centred`` puts it at 0).
AXIS_Y = 0.5
#: Normalisation bounds (not enforced): positions x in [-2, 14], y in [-8, 8], velocities ±0.25.
POSITION_BOUNDS = ((-2.0, 14.0), (-8.0, 8.0))
VELOCITY_BOUND = 0.25
#: The arm's workspace: the disc of this radius around the base midpoint (0, axis_y).  The farthest
#: any node gets is 13.04, under full transverse contraction (which stretches the arm; the radius
#: leaves half a unit beyond it); random activations reach 11.0.  A goal outside it can never be
#: touched and is refused.
WORKSPACE_CENTRE = (0.0, AXIS_Y)
WORKSPACE_RADIUS = 13.5

_MUSCLES = ("dorsal", "transverse", "ventral")


def initial_state(n_compartments: int = N_COMPARTMENTS, axis_y: float = AXIS_Y) -> np.ndarray:
    """The rest pose: U[i] = (i, axis_y + ½), L[i] = (i, axis_y − ½), zero velocity, in the
    env's state layout (the competition's U[i] = (i, 1), L[i] = (i, 0) at ``axis_y`` = 0.5)."""
    n1 = n_compartments + 1
    y = np.zeros(4 * 2 * n1)
    for i in range(n1):
        y[4 * i] = i
        y[4 * i + 1] = axis_y + 0.5
        y[4 * (n1 + i)] = i
        y[4 * (n1 + i) + 1] = axis_y - 0.5
    return y


def muscle_constants(y0: np.ndarray, n_compartments: int = N_COMPARTMENTS):
    """(l0, kA, kP, kD), each (N, 3) in muscle order (dorsal, transverse, ventral), from pose y0.

    Longitudinal muscles: kX = ½ X w² / l0 with w the rest width |U[i] - L[i]| of the
    compartment's distal cross-section; transverse muscles: kX = X l0 (X = active, passive,
    damping constant).
    """
    n1 = n_compartments + 1
    p = y0.reshape(-1, 4)[:, :2]
    l0 = np.empty((n_compartments, 3))
    ka = np.empty_like(l0)
    kp = np.empty_like(l0)
    kd = np.empty_like(l0)
    for c in range(n_compartments):
        i = c + 1
        u0, u1, lo0, lo1 = p[i - 1], p[i], p[n1 + i - 1], p[n1 + i]
        width = float(np.linalg.norm(u1 - lo1))
        l0[c] = (np.linalg.norm(u1 - u0), np.linalg.norm(u1 - lo1), np.linalg.norm(lo1 - lo0))
        for j in (0, 2):
            s = 0.5 * width * width / l0[c, j]
            ka[c, j], kp[c, j], kd[c, j] = MUSCLE_ACTIVE * s, MUSCLE_PASSIVE * s, MUSCLE_DAMPING * s
        ka[c, 1], kp[c, 1], kd[c, 1] = (x * l0[c, 1] for x in (MUSCLE_ACTIVE, MUSCLE_PASSIVE, MUSCLE_DAMPING))
    return l0, ka, kp, kd


def _check_goals(goals: Any, axis_y: float = AXIS_Y) -> np.ndarray:
    try:
        arr = np.asarray(goals, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"goals must be a sequence of (x, y) pairs, got {goals!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
        raise ValueError(f"goals must be a non-empty sequence of (x, y) pairs, e.g. ((4, 2),), got {goals!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"goals must be finite, got {goals!r}")
    centre = (WORKSPACE_CENTRE[0], float(axis_y))
    far = np.hypot(arr[:, 0] - centre[0], arr[:, 1] - centre[1]) > WORKSPACE_RADIUS
    if far.any():
        g = tuple(float(v) for v in arr[np.argmax(far)])
        raise ValueError(f"goal {g} is outside the arm's workspace (farther than {WORKSPACE_RADIUS:g} "
                         f"from the base midpoint {centre})")
    return arr


class OctopusArmEnv(gym.Env):
    """The 2-D octopus arm of Lee (2017) section 5.3 (Figures 5.3-5.7).

    The muscular-hydrostat model of Yekutieli et al. (2005) as packaged for the 2009 RL
    Competition, with 10 compartments and the base fixed (no base rotation, as in the
    dissertation).  The physics is in :mod:`sbrl.envs.octopus_physics` (compiled with numba);
    this docstring is the specification.

    Geometry.  22 nodes: an upper (dorsal) node U[i] and a lower (ventral) node L[i] for each
    cross-section i = 0..10; at rest U[i] = (i, 1), L[i] = (i, 0) (the arm lies straight to the
    right, unit-square compartments, its axis y = ``axis_y`` = 0.5) with zero velocity; another
    ``axis_y`` moves the whole rest pose to U[i] = (i, axis_y + ½), L[i] = (i, axis_y − ½)
    (the reading ``arm_centred``: 0, the base midpoint at (0, 0)).  Compartment c = 0..9 is the
    quadrilateral U[c], U[c+1], L[c+1], L[c].  The pair i = 0 is the fixed base.  Node-pair
    masses ``NODE_PAIR_MASSES``, to the settings file's ten digits (both nodes of pair i have
    the same mass).

    Spaces
        observation ``Box(-inf, inf, (88,), float64)``: ``obs[4k:4k+4] = (x, y, vx, vy)`` of
        node k, where k = i for U[i] and k = 11 + i for L[i] (upper nodes base to tip, then
        lower nodes base to tip; the base nodes k = 0 and 11 are constant).  With
        ``goal_in_obs=True`` the current goal (gx, gy) is appended: 90 values.
        action ``Box(0, 1, (30,), float64)``: ``action[3c + j]`` is the activation of muscle j
        of compartment c (c = 0 at the base), j = 0 dorsal (U[c]-U[c+1]), 1 transverse
        (U[c+1]-L[c+1]), 2 ventral (L[c+1]-L[c]) -- the reference's order, without its two
        base-rotation actions.  Values outside [0, 1] (±inf included) are clipped, as in the
        reference; an action of another shape or with a NaN is refused (``ValueError``).

    Dynamics (forces recomputed at every RK4 stage; see ``octopus_physics``):
        muscles ``F = (kA a + kP)(u - 0.4)`` for u = l/l0 > 0.4, plus damping kD times the
        relative velocity along the muscle (kD < 0, opposing the change of length); longitudinal
        kX = ½ X w²/l0, transverse kX = X l0, with X = 0.1 (active), 0.05 (passive), -0.3
        (damping).  Constant-area pressure ``f = sign(A) sign(dA) sqrt(10 |dA|)``,
        dA = |A| - |A0|, pushing every corner along its two adjacent edges' normals.  Gravity
        (0, -0.01 m) and below the surface y = 5 buoyancy (0, +0.01 m).  Quadratic drag on the
        distal nodes of every compartment, 0.2 along and 1 across the arm axis.  Classical RK4,
        h = 0.2, 25 substeps per step.

    Notes on the model, reproduced rather than "fixed":
        * The passive muscle term is non-zero at rest, so the straight pose is not an
          equilibrium; at zero activation the arm contracts a little and then keeps a small
          sustained oscillation (period 5 RK4 substeps, node speeds about 0.01, no drift).
        * Trajectories are sensitive to rounding: runs that differ at 1e-15 part visibly after
          a few steps.  Same seed and same actions give identical trajectories.
        * The constants are those of the competition's settings.xml (listed above), not the
          compiled-in defaults of its Java class (friction 0.4, passive 0.04, min length 0.1,
          damping -1.0, a tapered arm).

    Task.  Touch the goal with any part of the arm: the goal point lies inside a compartment
    quadrilateral (non-zero winding, as the reference's ``Shape.contains``), checked after each
    step.  Reward -0.01 per step, and 10 on the step that touches (that step earns 10, not
    10 - 0.01).  The reference's extra penalty on the summed activation is not used: the
    dissertation gives only -0.01 and +10.

    Termination: touching the goal.  Truncation: registered ``max_episode_steps=1000``.

    What differs from the RL-Competition version: the base is fixed (no base-rotation state or
    actions, so 30 not 32 actions); the observation is the dissertation's 88 values (all 22
    nodes, base included) instead of the competition's 82 (base angle and angular velocity
    plus the 20 free nodes); no activation penalty; one point goal instead of the
    competition's target/food tasks.

    Start state: the rest pose, always (the dissertation's "straight toward the right"); there
    is no randomness in the arm.  Goals: ``goals`` (default ``((4, 2),)``) are used in turn,
    one per episode (``goal_order="cycle"``: episode k uses ``goals[k % len(goals)]``; a
    seeded ``reset(seed=...)`` restarts the cycle at ``goals[0]``), or drawn uniformly with the
    env's ``np_random`` (``goal_order="random"``).  Figure 5.7 uses
    ``goals=((4, 2), (4, -2)), goal_in_obs=True``.  ``reset(options={"goal": (x, y)})`` sets
    the goal of one episode without advancing the cycle.  A goal must lie in the workspace, the
    disc of radius ``WORKSPACE_RADIUS`` = 13.5 around the base midpoint (0, axis_y): the farthest
    a node gets is 13.04, under full transverse contraction; a goal beyond it is refused.

    Rendering: ``render_mode="rgb_array"`` draws the arm's compartments (shaded by their mean
    activation, muscles from grey to red), the water surface, the base and the goal, as in
    Figure 5.4 (480 x 480 px, world box x in [-1.5, 12.5], y in [-7, 7]).

    Attributes
        ``state_bounds``: normalisation bounds, not enforced: x in [-2, 14], y in [-8, 8],
        velocities in [-0.25, 0.25] (node speeds stay below about 0.13 under random bang-bang
        activations), and for the appended goal the position bounds.
        ``goals`` (n, 2) array, ``goal`` the current goal, ``rest_areas`` (10,),
        ``state`` the 88-value physics state, ``n_compartments`` = 10,
        ``node_positions()`` -> (22, 2), ``compartment_areas()`` -> (10,) signed areas.

    Info: ``{"goal": (gx, gy) array, "touched": bool}``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    n_compartments = N_COMPARTMENTS
    muscle_names = _MUSCLES

    def __init__(
        self,
        goals: Sequence[Sequence[float]] = DEFAULT_GOALS,
        goal_order: str = "cycle",
        goal_in_obs: bool = False,
        axis_y: float = AXIS_Y,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if goal_order not in ("cycle", "random"):
            raise ValueError(f"goal_order must be 'cycle' or 'random', got {goal_order!r}")
        self.render_mode = render_mode
        if not np.isfinite(axis_y) or abs(axis_y) > POSITION_BOUNDS[1][1] - 1.0:
            raise ValueError(f"axis_y must be a finite y within the position bounds {POSITION_BOUNDS[1]}, got {axis_y!r}")
        self.axis_y = float(axis_y)
        self.goals = _check_goals(goals, self.axis_y)
        self.goal_order = goal_order
        self.goal_in_obs = bool(goal_in_obs)
        n = N_COMPARTMENTS
        n_nodes = 2 * (n + 1)
        self._y0 = initial_state(n, self.axis_y)
        self._mass = np.array(NODE_PAIR_MASSES + NODE_PAIR_MASSES, dtype=np.float64)
        self.rest_areas = compartment_areas(self._y0, n)
        self._l0, self._ka, self._kp, self._kd = muscle_constants(self._y0, n)
        self._activation = np.zeros((n, 3))
        self.state = self._y0.copy()
        self.goal = self.goals[0].copy()
        self._episode = 0

        obs_dim = 4 * n_nodes + (2 if self.goal_in_obs else 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(obs_dim,), dtype=np.float64)
        self.action_space = spaces.Box(0.0, 1.0, shape=(3 * n,), dtype=np.float64)
        (xlo, xhi), (ylo, yhi) = POSITION_BOUNDS
        node_lo = np.array([xlo, ylo, -VELOCITY_BOUND, -VELOCITY_BOUND])
        node_hi = np.array([xhi, yhi, VELOCITY_BOUND, VELOCITY_BOUND])
        low, high = np.tile(node_lo, n_nodes), np.tile(node_hi, n_nodes)
        if self.goal_in_obs:
            low = np.concatenate([low, [xlo, ylo]])
            high = np.concatenate([high, [xhi, yhi]])
        self.state_bounds = (low, high)

    # ---- model access --------------------------------------------------------------------------
    def node_positions(self) -> np.ndarray:
        """(22, 2) node positions: rows 0..10 are U[0..10], rows 11..21 are L[0..10]."""
        return self.state.reshape(-1, 4)[:, :2].copy()

    def compartment_areas(self) -> np.ndarray:
        """Signed areas of the 10 compartments (all 1.0 at rest)."""
        return compartment_areas(self.state, N_COMPARTMENTS)

    def goal_touched(self, goal: Sequence[float] | None = None) -> bool:
        """Whether ``goal`` (default: the current goal) lies inside a compartment."""
        g = self.goal if goal is None else np.asarray(goal, dtype=np.float64)
        return bool(goal_touched(self.state, N_COMPARTMENTS, float(g[0]), float(g[1])))

    def _obs(self) -> np.ndarray:
        if self.goal_in_obs:
            return np.concatenate([self.state, self.goal])
        return self.state.copy()

    # ---- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._episode = 0
        goal = option(options, "goal")
        if goal is not None:
            self.goal = _check_goals([goal], self.axis_y)[0]
        elif self.goal_order == "random":
            self.goal = self.goals[int(self.np_random.integers(len(self.goals)))].copy()
        else:
            self.goal = self.goals[self._episode % len(self.goals)].copy()
            self._episode += 1
        self.state = self._y0.copy()
        self._activation[:] = 0.0
        return self._obs(), {"goal": self.goal.copy(), "touched": False}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (3 * N_COMPARTMENTS,):
            raise ValueError(f"action must have shape ({3 * N_COMPARTMENTS},), got {a.shape}")
        if np.isnan(a).any():
            raise ValueError(f"action contains NaN at index {int(np.flatnonzero(np.isnan(a))[0])}")
        np.clip(a.reshape(N_COMPARTMENTS, 3), 0.0, 1.0, out=self._activation)
        octopus_step(
            self.state, self._activation, self._mass, self.rest_areas, self._l0, self._ka,
            self._kp, self._kd, PRESSURE, GRAVITY, SURFACE_LEVEL, MUSCLE_MIN_LENGTH,
            FRICTION_TANGENTIAL, FRICTION_PERPENDICULAR, RK4_H, RK4_SUBSTEPS,
        )
        touched = self.goal_touched()
        reward = GOAL_REWARD if touched else STEP_REWARD
        return self._obs(), reward, touched, False, {"goal": self.goal.copy(), "touched": touched}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        cv = Canvas(480, 480, (-1.5, 12.5), (-7.0, 7.0), background=(250, 250, 250))
        cv.fill_rect(-1.5, -7.0, 12.5, SURFACE_LEVEL, (214, 232, 248))  # water
        cv.line((-1.5, SURFACE_LEVEL), (12.5, SURFACE_LEVEL), (70, 120, 190), 2.0)
        p = self.state.reshape(-1, 4)[:, :2]
        n1 = N_COMPARTMENTS + 1
        act = self._activation

        def muscle_color(level: float):
            level = float(np.clip(level, 0.0, 1.0))
            return (int(110 + 145 * level), int(100 - 70 * level), int(100 - 70 * level))

        for c in range(N_COMPARTMENTS):
            i = c + 1
            quad = [p[i - 1], p[i], p[n1 + i], p[n1 + i - 1]]
            shade = float(act[c].mean())
            cv.fill_polygon(quad, (int(240 - 20 * shade), int(190 - 90 * shade), int(170 - 90 * shade)))
            cv.line(p[i - 1], p[i], muscle_color(act[c, 0]), 3.0)  # dorsal
            cv.line(p[n1 + i], p[n1 + i - 1], muscle_color(act[c, 2]), 3.0)  # ventral
            cv.line(p[i], p[n1 + i], muscle_color(act[c, 1]), 2.0)  # transverse
        cv.line(p[0], p[n1], (40, 40, 40), 4.0)  # the fixed base
        for k in range(2 * n1):
            cv.disc(p[k], 2.5, (60, 40, 40))
        touched = self.goal_touched()
        cv.disc(self.goal, cv.scale_px(0.22), (40, 170, 60) if touched else (230, 160, 0))
        cv.disc(self.goal, cv.scale_px(0.09), (120, 60, 0))
        return cv.frame()
