"""Feedback-MPPI: the local gain K = du*/dx0 from differentiated rollouts.

Belvedere, Ziegltrum, Turrisi, Modugno, "Feedback-MPPI: fast sampling-based
MPC via rollout differentiation". With weights ``w_k = softmax(-S_k / lambda)``
and ``u* = sum_k w_k u_k,0`` (the sampled controls do not depend on ``x0``)::

    du*/dx0 = -(1 / lambda) sum_k w_k (u_k,0 - u*) (dS_k/dx0)^T

``dS_k/dx0`` comes from the adjoint pass in
:func:`skygrip_agents.control.mppi_kernels.rollout_gradients`, run only on the highest-weight
rollouts that together carry a given fraction of the weight (the others add
at most ``1 - fraction`` of it).

Gains act on the 13-D error state (tangent space of the model state)::

    dx[0:3]   position error (m, world)
    dx[3:6]   velocity error (m/s, world)
    dx[6:9]   attitude error, rotation vector in the body frame (rad):
              q = q_ref (x) exp(dx[6:9] / 2)
    dx[9:12]  body-rate error (rad/s)
    dx[12]    collective-thrust error (N)
"""

from __future__ import annotations

import numpy as np

ERROR_DIM = 13


def select_samples(weights: np.ndarray, fraction: float, max_samples: int) -> np.ndarray:
    """Indices of the fewest heaviest samples whose weights sum to ``fraction``.

    At most ``max_samples`` indices, heaviest first.
    """
    n = weights.shape[0]
    if max_samples < n:
        top = np.argpartition(weights, n - max_samples)[n - max_samples :]
    else:
        top = np.arange(n)
    top = top[np.argsort(weights[top])[::-1]]
    count = int(np.searchsorted(np.cumsum(weights[top]), fraction)) + 1
    return np.ascontiguousarray(top[: min(count, top.shape[0])])


def _quat_tangent_basis(q: np.ndarray) -> np.ndarray:
    """(4, 3): column j is dq/d(theta_j) = q (x) [0, e_j] / 2 for q = q0 (x) exp(theta/2)."""
    w, x, y, z = q
    return 0.5 * np.array([[-x, -y, -z], [w, -z, y], [z, w, -x], [-y, x, w]])


def to_error_gradients(grads: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """Map model-state gradients (n, 14) at attitude ``q0`` to error-state gradients (n, 13)."""
    out = np.empty((grads.shape[0], ERROR_DIM))
    out[:, 0:6] = grads[:, 0:6]
    out[:, 6:9] = grads[:, 6:10] @ _quat_tangent_basis(q0)
    out[:, 9:13] = grads[:, 10:14]
    return out


def gain(
    weights: np.ndarray, first_controls: np.ndarray, u_star: np.ndarray, cost_grads: np.ndarray,
    temperature: float,
) -> np.ndarray:  # fmt: skip
    """K (4, 13) from selected samples' ``weights`` (n,), first controls (n, 4), and
    error-state cost gradients (n, 13)."""
    deviation = (first_controls - u_star) * weights[:, None]
    return -(deviation.T @ cost_grads) / temperature


def state_error(x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
    """Error state (13,) of model state ``x`` (14,) about ``x_ref`` (14,)."""
    dx = np.empty(ERROR_DIM)
    dx[0:6] = x[0:6] - x_ref[0:6]
    rw, rx, ry, rz = x_ref[6:10]
    w, a, b, c = x[6:10]
    # q_ref^-1 (x) q
    ew = rw * w + rx * a + ry * b + rz * c
    ex = rw * a - rx * w - ry * c + rz * b
    ey = rw * b - ry * w - rz * a + rx * c
    ez = rw * c - rz * w - rx * b + ry * a
    sign = 2.0 if ew >= 0.0 else -2.0
    dx[6], dx[7], dx[8] = sign * ex, sign * ey, sign * ez
    dx[9:13] = x[10:14] - x_ref[10:14]
    return dx
