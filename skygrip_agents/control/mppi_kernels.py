"""Numba kernels of the MPPI planner: the internal model, its adjoint, the cost.

All numba code of the planner lives in this one file on purpose: numba's
on-disk cache only watches the file that defines a function, so a kernel that
inlined a model step from another module would silently keep a stale copy.

Model (state layout and units in :mod:`skygrip_agents.control.quad_model`). One step of length
``dt`` under the rates-mode action ``u`` (4,) in [-1, 1]::

    T'     = T_cmd + aT (T - T_cmd),              aT = exp(-dt / ROTOR_TIME_CONSTANT)
    omega' = omega_cmd + ar (omega - omega_cmd),  ar = exp(-dt / RATE_TIME_CONSTANT)
    q'     = normalize(q + dt/2 q (x) [0, (omega + omega') / 2])
    m v'   = m v + dt (T' R(q') e3 - m g e3 - (c1 + c2 |v - w|)(v - w) + f_ext)
    p'     = p + dt v'

with ``T_cmd = MAX_COLLECTIVE_THRUST (u0 + 1) / 2`` and
``omega_cmd = u[1:4] MAX_BODY_RATES``. The lags are discretized exactly,
translation is semi-implicit Euler. :func:`step_vjp` is its hand-written adjoint.

Cost of one rollout (``x_t`` after step ``t - 1``, goal ``p_g, v_g, psi_g``)::

    S = sum_{t=1..H} l(x_t, u_{t-1}, u_{t-2}) + w_tp |p_H - p_g|^2 + w_tv |v_H - v_g|^2
    l = w_p |p - p_g|^2 + w_v |v - v_g|^2 + w_tilt (1 - R_zz) + w_yaw (1 - h . h_g)
        + w_r |omega|^2 + w_T (u0 - u0_hover)^2 + w_c |u[1:4]|^2 + w_s |u - u_prev|^2
        + w_be max(0, m_e - d_e)^2 + w_bb max(0, m_b - d_b)^2        (clearance barriers)
        + w_ba max(0, -n . v - g (d_e - m_e))^2                       (approach barrier)

where ``1 - R_zz = 2 (qx^2 + qy^2)`` and ``h`` is the horizontal part of body x
in the world (``h_g = [cos psi_g, sin psi_g]``). The barriers keep a flower's
plane at a distance: ``d_e = n . (p + R(q) r_e) - c - |n . R(q) a_y| - |n . R(q) a_z|``
for the end-effector plate (front-face centre ``r_e`` and half-extents ``a_y``,
``a_z`` in the body frame, the arm's pose at the solve: the nearest corner of
the plate's face) and ``d_b = n . p - c`` for the body, with the plane
``n . x = c`` of the flower's face (goal entries ``G_NORMAL``, ``G_PLANE``,
``G_EE``, ``G_PLATE_Y``, ``G_PLATE_Z``); ``n = 0`` turns them off and ``G_BARRIER_SCALE``
multiplies all three barrier terms. The EE barrier sees
the attitude: pitching to brake swings the arm hanging below the body toward
the flower, which a position cost on the body alone does not. The approach barrier
(a control-barrier-function condition) lets the body close in on the plane no faster
than ``g`` times the end-effector's clearance beyond its margin, so the plan brakes
early and gently instead of with a late pitch-up that would swing the tip in.

Exploration noise comes from a counter-based generator (splitmix64 of the
sample / step index keyed per solve) mapped through a 4096-level inverse normal
CDF table: exactly reproducible, ~10x cheaper than numpy's normals here, with
tails truncated at 3.5 sigma.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
from numba import njit, uint64

STATE_DIM = 14
CONTROL_DIM = 4

# Index of each entry of the ``params`` array (see skygrip_agents.control.quad_model.model_params).
P_MASS, P_GRAVITY, P_DT, P_THRUST_ALPHA, P_RATE_ALPHA, P_MAX_THRUST = range(6)
P_MAX_RATES = 6  # 3 entries
P_DRAG_LINEAR, P_DRAG_QUADRATIC = 9, 10
P_WIND = 11  # 3 entries
P_FORCE = 14  # 3 entries
PARAMS_SIZE = 17

# Index of each entry of the cost ``weights`` array (see skygrip_agents.control.mppi_settings.MPPICost).
W_POS, W_VEL, W_TILT, W_YAW, W_RATE, W_THRUST, W_CTRL_RATE, W_SMOOTH = range(8)
W_TERM_POS, W_TERM_VEL, W_HOVER_ACTION = 8, 9, 10
W_EE_BARRIER, W_EE_MARGIN, W_BODY_BARRIER, W_BODY_MARGIN = 11, 12, 13, 14
W_APPROACH_BARRIER, W_APPROACH_RATE = 15, 16
WEIGHTS_SIZE = 17
# ``goal`` array: [p_g (3), v_g (3), cos psi_g, sin psi_g, n (3), c, r_e (3), a_y (3), a_z (3),
# barrier scale].
G_NORMAL, G_PLANE, G_EE, G_PLATE_Y, G_PLATE_Z, G_BARRIER_SCALE = 8, 11, 12, 15, 18, 21
GOAL_SIZE = 22


def _normal_table(bits: int) -> np.ndarray:
    n = 1 << bits
    dist = NormalDist()
    table = np.array([dist.inv_cdf((i + 0.5) / n) for i in range(n)])
    return table / table.std()  # exactly unit variance after quantization


_NORMAL_TABLE = _normal_table(12)
_MASK = uint64(4095)
_GOLDEN = uint64(0x9E3779B97F4A7C15)


@njit(cache=True, error_model="numpy", inline="always")
def _splitmix64(z):
    z = z + _GOLDEN
    z = (z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)
    return z ^ (z >> uint64(31))


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _forward(px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, th, u0, u1, u2, u3, prm):
    """The one implementation of the model step (numba only).

    Returns ``(next_state, terms)``: the next state as a 14-tuple, and the
    intermediates :func:`step_vjp` linearizes about, ``terms = (th1, mx, my, mz,
    inv_n, bx, by, bz, rx, ry, rz, speed)`` (new thrust; half-step rotation
    vector ``m``; ``1 / |q~|``; body z ``b`` in the world; air-relative velocity
    ``r``; ``|r|``). :func:`step` drops the terms, and after inlining the
    compiler drops their arithmetic, so the rollouts pay nothing for them.
    """
    dt = prm[P_DT]
    t_cmd = prm[P_MAX_THRUST] * 0.5 * (u0 + 1.0)
    th1 = t_cmd + prm[P_THRUST_ALPHA] * (th - t_cmd)
    ar = prm[P_RATE_ALPHA]
    cx = u1 * prm[P_MAX_RATES]
    cy = u2 * prm[P_MAX_RATES + 1]
    cz = u3 * prm[P_MAX_RATES + 2]
    wx1 = cx + ar * (wx - cx)
    wy1 = cy + ar * (wy - cy)
    wz1 = cz + ar * (wz - cz)
    h = 0.25 * dt  # dt/2 times the 1/2 of the midpoint rate
    mx, my, mz = h * (wx + wx1), h * (wy + wy1), h * (wz + wz1)
    tw = qw - qx * mx - qy * my - qz * mz
    tx = qx + qw * mx + qy * mz - qz * my
    ty = qy + qw * my - qx * mz + qz * mx
    tz = qz + qw * mz + qx * my - qy * mx
    inv_n = 1.0 / math.sqrt(tw * tw + tx * tx + ty * ty + tz * tz)
    qw1, qx1, qy1, qz1 = tw * inv_n, tx * inv_n, ty * inv_n, tz * inv_n
    bx = 2.0 * (qx1 * qz1 + qw1 * qy1)
    by = 2.0 * (qy1 * qz1 - qw1 * qx1)
    bz = 1.0 - 2.0 * (qx1 * qx1 + qy1 * qy1)
    rx = vx - prm[P_WIND]
    ry = vy - prm[P_WIND + 1]
    rz = vz - prm[P_WIND + 2]
    speed = math.sqrt(rx * rx + ry * ry + rz * rz)
    drag = prm[P_DRAG_LINEAR] + prm[P_DRAG_QUADRATIC] * speed
    inv_m = 1.0 / prm[P_MASS]
    vx1 = vx + dt * inv_m * (th1 * bx - drag * rx + prm[P_FORCE])
    vy1 = vy + dt * inv_m * (th1 * by - drag * ry + prm[P_FORCE + 1])
    vz1 = vz + dt * (inv_m * (th1 * bz - drag * rz + prm[P_FORCE + 2]) - prm[P_GRAVITY])
    state = (
        px + dt * vx1, py + dt * vy1, pz + dt * vz1, vx1, vy1, vz1,
        qw1, qx1, qy1, qz1, wx1, wy1, wz1, th1,
    )  # fmt: skip
    return state, (th1, mx, my, mz, inv_n, bx, by, bz, rx, ry, rz, speed)


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def step(px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, th, u0, u1, u2, u3, prm):
    """One model step on scalars (numba only); returns the next state as a 14-tuple."""
    state, _ = _forward(px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, th, u0, u1, u2, u3, prm)
    return state


@njit(cache=True, fastmath=True, error_model="numpy")
def step_vjp(x, u, prm, adj_out, adj_in):
    """Adjoint of :func:`step` at ``x`` (14,), ``u`` (4,): ``adj_in = (dx'/dx)^T adj_out``."""
    dt = prm[P_DT]
    ar = prm[P_RATE_ALPHA]
    h = 0.25 * dt
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    nxt, terms = _forward(
        x[0], x[1], x[2], x[3], x[4], x[5], qw, qx, qy, qz, x[10], x[11], x[12], x[13],
        u[0], u[1], u[2], u[3], prm,
    )  # fmt: skip
    qw1, qx1, qy1, qz1 = nxt[6], nxt[7], nxt[8], nxt[9]
    th1, mx, my, mz, inv_n, bx, by, bz, rx, ry, rz, speed = terms
    # d|r|/dr = r / |r| below: finite at zero airspeed. (drag takes the 1e-12 too, as it always
    # has: a 1e-12 relative change, kept so that the gains stay bit-identical.)
    speed += 1e-12
    c2 = prm[P_DRAG_QUADRATIC]
    drag = prm[P_DRAG_LINEAR] + c2 * speed
    inv_m = 1.0 / prm[P_MASS]

    # p' = p + dt v',  v' = v + dt acc
    adj_in[0], adj_in[1], adj_in[2] = adj_out[0], adj_out[1], adj_out[2]
    vbx = adj_out[3] + dt * adj_out[0]
    vby = adj_out[4] + dt * adj_out[1]
    vbz = adj_out[5] + dt * adj_out[2]
    # acc = (T' b - drag r + f) / m - g e3
    abx, aby, abz = dt * inv_m * vbx, dt * inv_m * vby, dt * inv_m * vbz
    th1_bar = adj_out[13] + abx * bx + aby * by + abz * bz
    bbx, bby, bbz = th1 * abx, th1 * aby, th1 * abz
    rdot = -(rx * abx + ry * aby + rz * abz) * c2 / speed
    adj_in[3] = vbx - drag * abx + rdot * rx
    adj_in[4] = vby - drag * aby + rdot * ry
    adj_in[5] = vbz - drag * abz + rdot * rz
    # b = R(q') e3
    gw = adj_out[6] + 2.0 * (qy1 * bbx - qx1 * bby)
    gx = adj_out[7] + 2.0 * (qz1 * bbx - qw1 * bby - 2.0 * qx1 * bbz)
    gy = adj_out[8] + 2.0 * (qw1 * bbx + qz1 * bby - 2.0 * qy1 * bbz)
    gz = adj_out[9] + 2.0 * (qx1 * bbx + qy1 * bby)
    # q' = q~ / |q~|
    dot = qw1 * gw + qx1 * gx + qy1 * gy + qz1 * gz
    gw = (gw - qw1 * dot) * inv_n
    gx = (gx - qx1 * dot) * inv_n
    gy = (gy - qy1 * dot) * inv_n
    gz = (gz - qz1 * dot) * inv_n
    # q~ = q + q (x) [0, m], linear in q and in m
    adj_in[6] = gw + mx * gx + my * gy + mz * gz
    adj_in[7] = gx - mx * gw - mz * gy + my * gz
    adj_in[8] = gy - my * gw + mz * gx - mx * gz
    adj_in[9] = gz - mz * gw - my * gx + mx * gy
    mbx = -qx * gw + qw * gx + qz * gy - qy * gz
    mby = -qy * gw - qz * gx + qw * gy + qx * gz
    mbz = -qz * gw + qy * gx - qx * gy + qw * gz
    # m = h (omega + omega'),  omega' = c + ar (omega - c)
    adj_in[10] = h * mbx + ar * (adj_out[10] + h * mbx)
    adj_in[11] = h * mby + ar * (adj_out[11] + h * mby)
    adj_in[12] = h * mbz + ar * (adj_out[12] + h * mbz)
    adj_in[13] = prm[P_THRUST_ALPHA] * th1_bar


@njit(cache=True, fastmath=True, error_model="numpy")
def step_array(x, u, prm, out):
    """:func:`step` on arrays: ``out`` (14,) = next state from ``x`` (14,), ``u`` (4,)."""
    res = step(
        x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11], x[12], x[13],
        u[0], u[1], u[2], u[3], prm,
    )  # fmt: skip
    for i in range(STATE_DIM):
        out[i] = res[i]


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _stage_cost(px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, goal, wts):
    """State part of ``l`` on scalars."""
    ex, ey, ez = px - goal[0], py - goal[1], pz - goal[2]
    fx, fy, fz = vx - goal[3], vy - goal[4], vz - goal[5]
    hx = 1.0 - 2.0 * (qy * qy + qz * qz)
    hy = 2.0 * (qx * qy + qw * qz)
    return (
        wts[W_POS] * (ex * ex + ey * ey + ez * ez)
        + wts[W_VEL] * (fx * fx + fy * fy + fz * fz)
        + wts[W_TILT] * 2.0 * (qx * qx + qy * qy)
        + wts[W_YAW] * (1.0 - hx * goal[6] - hy * goal[7])
        + wts[W_RATE] * (wx * wx + wy * wy + wz * wz)
        + _barrier_cost(px, py, pz, vx, vy, vz, qw, qx, qy, qz, goal, wts)
    )


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _rotate(qw, qx, qy, qz, rx, ry, rz):
    """R(q) r for the body-frame vector r."""
    # R r = r + 2 w (q x r) + 2 q x (q x r), q = (qx, qy, qz)
    cx, cy, cz = qy * rz - qz * ry, qz * rx - qx * rz, qx * ry - qy * rx
    return (rx + 2.0 * (qw * cx + qy * cz - qz * cy),
            ry + 2.0 * (qw * cy + qz * cx - qx * cz),
            rz + 2.0 * (qw * cz + qx * cy - qy * cx))


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _plate_reach(qw, qx, qy, qz, goal):
    """How far the plate's nearest corner is in front of the body along n: n . R (r_e) - corners.

    ``n . R r = (R^T n) . r``: the normal goes into the body frame once (the conjugate
    rotation) and meets the three body vectors there."""
    bx, by, bz = _rotate(qw, -qx, -qy, -qz, goal[G_NORMAL], goal[G_NORMAL + 1], goal[G_NORMAL + 2])
    ee = bx * goal[G_EE] + by * goal[G_EE + 1] + bz * goal[G_EE + 2]
    ay = bx * goal[G_PLATE_Y] + by * goal[G_PLATE_Y + 1] + bz * goal[G_PLATE_Y + 2]
    az = bx * goal[G_PLATE_Z] + by * goal[G_PLATE_Z + 1] + bz * goal[G_PLATE_Z + 2]
    return ee - abs(ay) - abs(az)


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _barrier_cost(px, py, pz, vx, vy, vz, qw, qx, qy, qz, goal, wts):
    """The clearance barriers of the end-effector and the body (0 while clear or off)."""
    nx, ny, nz = goal[G_NORMAL], goal[G_NORMAL + 1], goal[G_NORMAL + 2]
    body = nx * px + ny * py + nz * pz - goal[G_PLANE]
    cost = 0.0
    gap = wts[W_BODY_MARGIN] - body
    if gap > 0.0 and (nx != 0.0 or ny != 0.0 or nz != 0.0):
        cost += wts[W_BODY_BARRIER] * gap * gap
    if nx != 0.0 or ny != 0.0 or nz != 0.0:
        clear = body + _plate_reach(qw, qx, qy, qz, goal) - wts[W_EE_MARGIN]  # < 0: inside the margin
        if clear < 0.0:
            cost += wts[W_EE_BARRIER] * clear * clear
        # Approach barrier: the body may close in on the plane no faster than rate * clearance.
        excess = -(nx * vx + ny * vy + nz * vz) - wts[W_APPROACH_RATE] * clear
        if excess > 0.0:
            cost += wts[W_APPROACH_BARRIER] * excess * excess
    return goal[G_BARRIER_SCALE] * cost


@njit(cache=True, fastmath=True, error_model="numpy")
def _stage_cost_grad(x, goal, wts, terminal, out):
    """Gradient of the state part of ``l`` (or of the terminal cost) at ``x`` (14,).

    The barriers enter through the position only (the EE barrier's dependence on
    the attitude is left out of the Feedback-MPPI gain).
    """
    wp, wv = (wts[W_TERM_POS], wts[W_TERM_VEL]) if terminal else (wts[W_POS], wts[W_VEL])
    for i in range(3):
        out[i] = 2.0 * wp * (x[i] - goal[i])
        out[3 + i] = 2.0 * wv * (x[3 + i] - goal[3 + i])
        out[10 + i] = 0.0 if terminal else 2.0 * wts[W_RATE] * x[10 + i]
    out[13] = 0.0
    if terminal:
        out[6] = out[7] = out[8] = out[9] = 0.0
        return
    nx, ny, nz = goal[G_NORMAL], goal[G_NORMAL + 1], goal[G_NORMAL + 2]
    if nx != 0.0 or ny != 0.0 or nz != 0.0:
        body = nx * x[0] + ny * x[1] + nz * x[2] - goal[G_PLANE]
        reach = _plate_reach(x[6], x[7], x[8], x[9], goal)
        pull = 0.0  # d(barriers)/d(distance to the plane), <= 0
        gap = wts[W_BODY_MARGIN] - body
        if gap > 0.0:
            pull -= 2.0 * wts[W_BODY_BARRIER] * gap
        gap = wts[W_EE_MARGIN] - (body + reach)
        if gap > 0.0:
            pull -= 2.0 * wts[W_EE_BARRIER] * gap
        pull *= goal[G_BARRIER_SCALE]
        out[0] += pull * nx
        out[1] += pull * ny
        out[2] += pull * nz
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    c, s = goal[6], goal[7]
    wt, wy = wts[W_TILT], wts[W_YAW]
    out[6] = -wy * 2.0 * qz * s
    out[7] = 4.0 * wt * qx - wy * 2.0 * qy * s
    out[8] = 4.0 * wt * qy - wy * (2.0 * qx * s - 4.0 * qy * c)
    out[9] = -wy * (2.0 * qw * s - 4.0 * qz * c)


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _control_cost(u0, u1, u2, u3, p0, p1, p2, p3, wts):
    d0, d1, d2, d3 = u0 - p0, u1 - p1, u2 - p2, u3 - p3
    e = u0 - wts[W_HOVER_ACTION]
    return (
        wts[W_THRUST] * e * e
        + wts[W_CTRL_RATE] * (u1 * u1 + u2 * u2 + u3 * u3)
        + wts[W_SMOOTH] * (d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3)
    )


@njit(cache=True, error_model="numpy", inline="always")
def _as_tuple4(a):
    return (a[0], a[1], a[2], a[3])


@njit(cache=True, error_model="numpy", inline="always")
def _params_tuple(prm):
    return (
        prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7], prm[8], prm[9], prm[10],
        prm[11], prm[12], prm[13], prm[14], prm[15], prm[16],
    )  # fmt: skip


@njit(cache=True, error_model="numpy", inline="always")
def _weights_tuple(w):
    return (
        w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8], w[9], w[10], w[11], w[12], w[13], w[14],
        w[15], w[16],
    )  # fmt: skip


@njit(cache=True, error_model="numpy", inline="always")
def _goal_tuple(g):
    return (
        g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8], g[9], g[10], g[11], g[12], g[13], g[14],
        g[15], g[16], g[17], g[18], g[19], g[20], g[21],
    )  # fmt: skip


@njit(cache=True, fastmath=True, error_model="numpy")
def _sample_step(base, nominal_t, sigma, a, b, low, high, noise, controls_t):
    """Noise e_t = b e_{t-1} + a sigma n_t and clipped controls (4, K) of one step."""
    n0, n1, n2, n3 = nominal_t
    s0, s1, s2, s3 = sigma
    lo0, lo1, lo2, lo3 = low
    hi0, hi1, hi2, hi3 = high
    for k in range(noise.shape[1]):
        z = _splitmix64(base + uint64(k))
        e0 = b * noise[0, k] + a * s0 * _NORMAL_TABLE[z & _MASK]
        e1 = b * noise[1, k] + a * s1 * _NORMAL_TABLE[(z >> uint64(12)) & _MASK]
        e2 = b * noise[2, k] + a * s2 * _NORMAL_TABLE[(z >> uint64(24)) & _MASK]
        e3 = b * noise[3, k] + a * s3 * _NORMAL_TABLE[(z >> uint64(36)) & _MASK]
        noise[0, k], noise[1, k], noise[2, k], noise[3, k] = e0, e1, e2, e3
        controls_t[0, k] = min(max(n0 + e0, lo0), hi0)
        controls_t[1, k] = min(max(n1 + e1, lo1), hi1)
        controls_t[2, k] = min(max(n2 + e2, lo2), hi2)
        controls_t[3, k] = min(max(n3 + e3, lo3), hi3)


@njit(cache=True, fastmath=True, error_model="numpy")
def _rollout_costs(x0, controls, u_prev, prm, goal, wts, costs):
    """Cost S_k of every sampled control sequence ``controls`` (H, 4, K).

    One sample at a time with the state in registers: with the samples in the
    inner loop the state would round-trip through memory that LLVM cannot
    prove unaliased, which measured 2x slower here.
    """
    horizon = controls.shape[0]
    for k in range(costs.shape[0]):
        px, py, pz, vx, vy, vz = x0[0], x0[1], x0[2], x0[3], x0[4], x0[5]
        qw, qx, qy, qz, wx, wy, wz, th = x0[6], x0[7], x0[8], x0[9], x0[10], x0[11], x0[12], x0[13]
        p0, p1, p2, p3 = u_prev
        total = 0.0
        for t in range(horizon):
            u0, u1 = controls[t, 0, k], controls[t, 1, k]
            u2, u3 = controls[t, 2, k], controls[t, 3, k]
            px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, th = step(
                px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, th, u0, u1, u2, u3, prm
            )
            total += _stage_cost(
                px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, goal, wts
            ) + _control_cost(u0, u1, u2, u3, p0, p1, p2, p3, wts)
            p0, p1, p2, p3 = u0, u1, u2, u3
        ex, ey, ez = px - goal[0], py - goal[1], pz - goal[2]
        fx, fy, fz = vx - goal[3], vy - goal[4], vz - goal[5]
        total += wts[W_TERM_POS] * (ex * ex + ey * ey + ez * ez)
        costs[k] = total + wts[W_TERM_VEL] * (fx * fx + fy * fy + fz * fz)


@njit(cache=True, fastmath=True, error_model="numpy")
def mppi_iteration(
    x0, nominal, u_prev, sigma, rho, u_low, u_high, key, lam, prm, goal, wts,
    noise, controls, costs, weights, plan,
):  # fmt: skip
    """One MPPI iteration: sample, roll out, weight, average.

    Args (shapes with K samples, H steps):
        x0 (14,) initial state; nominal (H, 4) warm-start plan; u_prev (4,) last
        applied control; sigma (4,) noise std; rho AR(1) noise correlation
        between steps; u_low, u_high (4,) limits; key (uint64) noise key;
        lam temperature; prm, goal, wts model / goal / cost arrays.
        noise (4, K) work buffer.
    Writes:
        controls (H, 4, K) clipped sampled controls (sample 0 = the nominal),
        costs (K,), weights (K,) = softmax(-costs / lam), plan (H, 4) = the
        weighted average of ``controls``.
    """
    horizon = nominal.shape[0]
    n = costs.shape[0]
    pt, gt, wt = _params_tuple(prm), _goal_tuple(goal), _weights_tuple(wts)
    sig, lo, hi = _as_tuple4(sigma), _as_tuple4(u_low), _as_tuple4(u_high)
    innov = math.sqrt(1.0 - rho * rho)
    noise[:, :] = 0.0
    for t in range(horizon):
        a, b = (innov, rho) if t > 0 else (1.0, 0.0)
        _sample_step(key + uint64(t * n), _as_tuple4(nominal[t]), sig, a, b, lo, hi, noise, controls[t])
        for j in range(CONTROL_DIM):
            noise[j, 0] = 0.0
            controls[t, j, 0] = min(max(nominal[t, j], u_low[j]), u_high[j])
    x0t = (
        x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], x0[6], x0[7], x0[8], x0[9], x0[10], x0[11],
        x0[12], x0[13],
    )  # fmt: skip
    _rollout_costs(x0t, controls, _as_tuple4(u_prev), pt, gt, wt, costs)
    best = costs[0]
    for k in range(n):
        best = min(best, costs[k])
    total = 0.0
    for k in range(n):
        weights[k] = math.exp(-(costs[k] - best) / lam)
        total += weights[k]
    for k in range(n):
        weights[k] /= total
    for t in range(horizon):
        for j in range(CONTROL_DIM):
            acc = 0.0
            for k in range(n):
                acc += weights[k] * controls[t, j, k]
            plan[t, j] = acc


@njit(cache=True, fastmath=True, error_model="numpy")
def rollout_gradients(x0, controls, samples, prm, goal, wts, grads):
    """Gradient of each selected rollout's cost w.r.t. the initial state.

    Reverse (adjoint) pass along the stored open-loop controls: the sampled
    controls do not depend on ``x0``, only the states do.

    Args:
        x0 (14,); controls (H, 4, K) from :func:`mppi_iteration`; samples (n,)
        indices of the rollouts to differentiate; prm, goal, wts as there.
    Writes:
        grads (n, 14) = dS_k / dx0.
    """
    horizon = controls.shape[0]
    traj = np.empty((horizon + 1, STATE_DIM))
    u = np.empty(CONTROL_DIM)
    adj = np.empty(STATE_DIM)
    adj_prev = np.empty(STATE_DIM)
    g = np.empty(STATE_DIM)
    for m in range(samples.shape[0]):
        k = samples[m]
        traj[0] = x0
        for t in range(horizon):
            for j in range(CONTROL_DIM):
                u[j] = controls[t, j, k]
            step_array(traj[t], u, prm, traj[t + 1])
        _stage_cost_grad(traj[horizon], goal, wts, True, adj)
        _stage_cost_grad(traj[horizon], goal, wts, False, g)
        for i in range(STATE_DIM):
            adj[i] += g[i]
        for t in range(horizon - 1, -1, -1):
            for j in range(CONTROL_DIM):
                u[j] = controls[t, j, k]
            step_vjp(traj[t], u, prm, adj, adj_prev)
            if t > 0:
                _stage_cost_grad(traj[t], goal, wts, False, g)
                for i in range(STATE_DIM):
                    adj[i] = adj_prev[i] + g[i]
        for i in range(STATE_DIM):
            grads[m, i] = adj_prev[i]


@njit(cache=True, fastmath=True, error_model="numpy")
def simulate(x0, plan, prm, traj):
    """Roll the model along ``plan`` (H, 4) from ``x0``: ``traj`` (H + 1, 14)."""
    traj[0] = x0
    for t in range(plan.shape[0]):
        step_array(traj[t], plan[t], prm, traj[t + 1])


@njit(cache=True, fastmath=True, error_model="numpy")
def plate_clearance_min(traj, rows, normal, plane, ee, plate_y, plate_z):
    """Least ``n . p + (R^T n) . ee - |(R^T n) . plate_y| - |(R^T n) . plate_z| - plane`` over the
    first ``rows`` rows of ``traj`` (T, >= 10: position, velocity, quaternion wxyz): how far the
    nearest corner of the plate (``ee``, half sides ``plate_y`` / ``plate_z``, body frame) is in
    front of the plane ``n . x = plane`` (``normal`` a unit vector), as ``_plate_reach`` measures it."""
    nx, ny, nz = normal[0], normal[1], normal[2]
    best = math.inf
    for t in range(min(rows, traj.shape[0])):
        bx, by, bz = _rotate(traj[t, 6], -traj[t, 7], -traj[t, 8], -traj[t, 9], nx, ny, nz)
        reach = (bx * ee[0] + by * ee[1] + bz * ee[2]
                 - abs(bx * plate_y[0] + by * plate_y[1] + bz * plate_y[2])
                 - abs(bx * plate_z[0] + by * plate_z[1] + bz * plate_z[2]))
        clearance = nx * traj[t, 0] + ny * traj[t, 1] + nz * traj[t, 2] - plane + reach
        best = min(best, clearance)
    return best
