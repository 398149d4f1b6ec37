"""Compiled physics of the 2-D octopus arm (Yekutieli et al. 2005, RL-Competition 2009 model).

This module holds the numba kernels behind :class:`sbrl.envs.octopus_arm.OctopusArmEnv`; the
env's docstring is the specification, this file is the model written out.

State layout
------------
The arm has ``N`` compartments and ``2N + 2`` nodes: an upper (dorsal) node ``U[i]`` and a lower
(ventral) node ``L[i]`` for every cross-section ``i = 0..N``.  Node ``U[i]`` has index ``i`` and
node ``L[i]`` has index ``N + 1 + i``.  The state is one flat float64 vector ``y`` of length
``4 (2N + 2)`` with ``y[4k : 4k + 4] = (x, y, vx, vy)`` of node ``k`` (so upper nodes base to tip,
then lower nodes base to tip).  The base pair ``U[0]``, ``L[0]`` is fixed: its derivative is zero.

Compartment ``c = 0..N-1`` (cross-sections ``i - 1 = c`` and ``i = c + 1``) is the quadrilateral,
in this corner order (the reference's ``d, dt, tv, v``)::

    d = U[i-1]  ->  dt = U[i]  ->  tv = L[i]  ->  v = L[i-1]

which runs clockwise for the straight arm, so its signed area is positive.

Forces (all recomputed at every RK4 stage)
------------------------------------------
* Muscles.  Per compartment a dorsal muscle ``d - dt``, a transverse muscle ``dt - tv`` and a
  ventral muscle ``tv - v``, with activation ``a`` in [0, 1].  With the muscle vector
  ``e = p2 - p1``, length ``l = |e|``, unit ``ê``, rest length ``l0`` and ``u = l / l0``::

      F = (kA a + kP)(u - Lmin)  if u > Lmin else 0
      F += kD * ((v1 - v2) . ê)            (kD < 0: the term opposes the change of length)

  and ``+F ê`` acts on node 1, ``-F ê`` on node 2 (``F > 0`` pulls the two ends together).
  Longitudinal muscles: ``kX = ½ X w² / l0`` with ``w`` the rest width ``|U[i] - L[i]|`` of the
  compartment's distal cross-section; transverse: ``kX = X l0``; ``X`` is the constant
  ``muscle_active``, ``muscle_passive`` or ``muscle_damping``.
* Constant-area pressure.  Signed area ``A = ½ rot90(tv - d) . (dt - v)`` with
  ``rot90(x, y) = (-y, x)``; ``dA = |A| - |A0|``;
  ``f = sign(A) sign(dA) sqrt(pressure |dA|)``; each corner gets
  ``f (rot270(cur - prev) + rot270(next - cur)) = f rot270(next - prev)`` with
  ``rot270(x, y) = (y, -x)`` (the full, unnormalised edge vectors), i.e. a push along the inward
  normals when the compartment is too large and outward when it is too small.
* Gravity ``(0, -g m)`` on every node and, while the node is below the surface (``y < surface``),
  buoyancy ``(0, +g m)``: under water they cancel.
* Fluid drag on the distal nodes of every compartment: on ``U[i]`` along the axis
  ``unit(U[i] - U[i-1])``, on ``L[i]`` along ``unit(L[i] - L[i-1])``; with ``v_t`` the velocity
  component along the axis and ``v_p`` the rest, ``F = -cT |v_t| v_t - cP |v_p| v_p``.

Integration: classical RK4, ``n_sub`` substeps of ``h`` (the environment uses 25 x 0.2 = one
step of duration 5), accelerations ``F / m``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "compartment_areas",
    "goal_touched",
    "octopus_derivatives",
    "octopus_step",
]


@njit(cache=True, fastmath=False)
def _muscle(y, f, n1, n2, l0, k_active, k_passive, k_damping, activation, min_length):
    """Add the force of one muscle between nodes ``n1`` and ``n2`` to the force array ``f``."""
    b1 = 4 * n1
    b2 = 4 * n2
    ex = y[b2] - y[b1]
    ey = y[b2 + 1] - y[b1 + 1]
    length = math.sqrt(ex * ex + ey * ey)
    if length <= 0.0:
        return  # the reference's scaleTo() of a zero vector is the zero vector
    ux = ex / length
    uy = ey / length
    u = length / l0
    mag = 0.0
    if u > min_length:
        mag = (k_active * activation + k_passive) * (u - min_length)
    # projected relative velocity (v1 - v2) . ê; negative while the muscle lengthens
    proj = (y[b1 + 2] - y[b2 + 2]) * ux + (y[b1 + 3] - y[b2 + 3]) * uy
    mag += proj * k_damping
    f[2 * n1] += mag * ux
    f[2 * n1 + 1] += mag * uy
    f[2 * n2] -= mag * ux
    f[2 * n2 + 1] -= mag * uy


@njit(cache=True, fastmath=False)
def _drag(y, f, target, axial, c_tangential, c_perpendicular):
    """Quadratic fluid drag on node ``target``, axis from node ``axial`` to ``target``."""
    bt = 4 * target
    ba = 4 * axial
    ax = y[bt] - y[ba]
    ay = y[bt + 1] - y[ba + 1]
    norm = math.sqrt(ax * ax + ay * ay)
    if norm > 0.0:
        ax /= norm
        ay /= norm
    vx = y[bt + 2]
    vy = y[bt + 3]
    vt = vx * ax + vy * ay  # signed tangential speed
    tx = vt * ax
    ty = vt * ay
    px = vx - tx
    py = vy - ty
    vp = math.sqrt(px * px + py * py)
    f[2 * target] += -c_tangential * abs(vt) * tx - c_perpendicular * vp * px
    f[2 * target + 1] += -c_tangential * abs(vt) * ty - c_perpendicular * vp * py


@njit(cache=True, fastmath=False)
def _signed_area(y, d, dt, tv, v):
    """Signed area ½ rot90(tv - d) . (dt - v) of the quadrilateral d, dt, tv, v."""
    px = y[4 * tv] - y[4 * d]
    py = y[4 * tv + 1] - y[4 * d + 1]
    qx = y[4 * dt] - y[4 * v]
    qy = y[4 * dt + 1] - y[4 * v + 1]
    # rot90(P) = (-py, px)
    return 0.5 * (-py * qx + px * qy)


@njit(cache=True, fastmath=False)
def _pressure_corner(y, f, prv, cur, nxt, fp):
    """Pressure force f * (rot270(cur - prev) + rot270(next - cur)) = f * rot270(next - prev)."""
    ex = y[4 * nxt] - y[4 * prv]
    ey = y[4 * nxt + 1] - y[4 * prv + 1]
    f[2 * cur] += fp * ey  # rot270(x, y) = (y, -x)
    f[2 * cur + 1] -= fp * ex


@njit(cache=True, fastmath=False)
def octopus_derivatives(
    y,
    activation,
    mass,
    rest_area,
    muscle_l0,
    muscle_ka,
    muscle_kp,
    muscle_kd,
    pressure,
    gravity,
    surface_level,
    min_length,
    c_tangential,
    c_perpendicular,
    forces,
    out,
):
    """Write dy/dt of the arm state ``y`` into ``out``.

    ``activation``, ``muscle_*`` are (N, 3) arrays in the muscle order (dorsal, transverse,
    ventral); ``rest_area`` is (N,); ``mass`` is (2N+2,); ``forces`` is (2(2N+2),) scratch space.
    """
    n_nodes = mass.shape[0]
    n_comp = rest_area.shape[0]
    n1 = n_comp + 1  # index of L[0]
    for k in range(2 * n_nodes):
        forces[k] = 0.0
    # gravity and buoyancy
    for k in range(n_nodes):
        fy = -gravity * mass[k]
        if surface_level - y[4 * k + 1] > 0.0:
            fy += gravity * mass[k]
        forces[2 * k + 1] += fy
    for c in range(n_comp):
        i = c + 1
        d = i - 1
        dt = i
        tv = n1 + i
        v = n1 + i - 1
        # constant-area pressure
        area = _signed_area(y, d, dt, tv, v)
        da = pressure * (abs(area) - abs(rest_area[c]))
        fp = math.copysign(1.0, area) * math.copysign(1.0, da) * math.sqrt(abs(da))
        if area == 0.0 or da == 0.0:
            fp = 0.0  # Math.signum(0) == 0 in the reference
        _pressure_corner(y, forces, v, d, dt, fp)
        _pressure_corner(y, forces, d, dt, tv, fp)
        _pressure_corner(y, forces, dt, tv, v, fp)
        _pressure_corner(y, forces, tv, v, d, fp)
        # muscles: dorsal d-dt, transverse dt-tv, ventral tv-v
        _muscle(y, forces, d, dt, muscle_l0[c, 0], muscle_ka[c, 0], muscle_kp[c, 0],
                muscle_kd[c, 0], activation[c, 0], min_length)
        _muscle(y, forces, dt, tv, muscle_l0[c, 1], muscle_ka[c, 1], muscle_kp[c, 1],
                muscle_kd[c, 1], activation[c, 1], min_length)
        _muscle(y, forces, tv, v, muscle_l0[c, 2], muscle_ka[c, 2], muscle_kp[c, 2],
                muscle_kd[c, 2], activation[c, 2], min_length)
        # drag on the distal nodes
        _drag(y, forces, dt, d, c_tangential, c_perpendicular)
        _drag(y, forces, tv, v, c_tangential, c_perpendicular)
    for k in range(n_nodes):
        b = 4 * k
        if k == 0 or k == n1:  # the fixed base pair
            out[b] = 0.0
            out[b + 1] = 0.0
            out[b + 2] = 0.0
            out[b + 3] = 0.0
        else:
            out[b] = y[b + 2]
            out[b + 1] = y[b + 3]
            out[b + 2] = forces[2 * k] / mass[k]
            out[b + 3] = forces[2 * k + 1] / mass[k]


@njit(cache=True, fastmath=False)
def octopus_step(
    y,
    activation,
    mass,
    rest_area,
    muscle_l0,
    muscle_ka,
    muscle_kp,
    muscle_kd,
    pressure,
    gravity,
    surface_level,
    min_length,
    c_tangential,
    c_perpendicular,
    h,
    n_sub,
):
    """Advance ``y`` in place by ``n_sub`` classical RK4 substeps of length ``h``."""
    n = y.shape[0]
    forces = np.empty(n // 2, dtype=np.float64)
    k1 = np.empty(n, dtype=np.float64)
    k2 = np.empty(n, dtype=np.float64)
    k3 = np.empty(n, dtype=np.float64)
    k4 = np.empty(n, dtype=np.float64)
    tmp = np.empty(n, dtype=np.float64)
    for _ in range(n_sub):
        octopus_derivatives(y, activation, mass, rest_area, muscle_l0, muscle_ka, muscle_kp,
                            muscle_kd, pressure, gravity, surface_level, min_length,
                            c_tangential, c_perpendicular, forces, k1)
        for j in range(n):
            tmp[j] = y[j] + 0.5 * h * k1[j]
        octopus_derivatives(tmp, activation, mass, rest_area, muscle_l0, muscle_ka, muscle_kp,
                            muscle_kd, pressure, gravity, surface_level, min_length,
                            c_tangential, c_perpendicular, forces, k2)
        for j in range(n):
            tmp[j] = y[j] + 0.5 * h * k2[j]
        octopus_derivatives(tmp, activation, mass, rest_area, muscle_l0, muscle_ka, muscle_kp,
                            muscle_kd, pressure, gravity, surface_level, min_length,
                            c_tangential, c_perpendicular, forces, k3)
        for j in range(n):
            tmp[j] = y[j] + h * k3[j]
        octopus_derivatives(tmp, activation, mass, rest_area, muscle_l0, muscle_ka, muscle_kp,
                            muscle_kd, pressure, gravity, surface_level, min_length,
                            c_tangential, c_perpendicular, forces, k4)
        for j in range(n):
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True, fastmath=False)
def compartment_areas(y, n_comp):
    """Signed areas of the ``n_comp`` compartments of state ``y`` (positive for the rest pose)."""
    out = np.empty(n_comp, dtype=np.float64)
    n1 = n_comp + 1
    for c in range(n_comp):
        i = c + 1
        out[c] = _signed_area(y, i - 1, i, n1 + i, n1 + i - 1)
    return out


@njit(cache=True, fastmath=False)
def goal_touched(y, n_comp, gx, gy):
    """True if the point (gx, gy) lies inside any compartment quadrilateral.

    Uses the non-zero winding rule, as ``java.awt.geom.GeneralPath.contains`` does in the
    reference simulator (for a simple quadrilateral this is plain insideness).
    """
    n1 = n_comp + 1
    xs = np.empty(4, dtype=np.float64)
    ys = np.empty(4, dtype=np.float64)
    for c in range(n_comp):
        i = c + 1
        nodes = (i - 1, i, n1 + i, n1 + i - 1)
        for j in range(4):
            xs[j] = y[4 * nodes[j]]
            ys[j] = y[4 * nodes[j] + 1]
        winding = 0
        for j in range(4):
            x0 = xs[j]
            y0 = ys[j]
            x1 = xs[(j + 1) % 4]
            y1 = ys[(j + 1) % 4]
            cross = (x1 - x0) * (gy - y0) - (gx - x0) * (y1 - y0)
            if y0 <= gy:
                if y1 > gy and cross > 0.0:
                    winding += 1
            else:
                if y1 <= gy and cross < 0.0:
                    winding -= 1
        if winding != 0:
            return True
    return False
