"""The planner's internal vehicle model, seen from Python.

State ``x`` (14,), world frame z up, SI units::

    x[0:3]    p      position (m)
    x[3:6]    v      velocity (m/s)
    x[6:10]   q      attitude quaternion wxyz, body (FLU) -> world
    x[10:13]  omega  body rates (rad/s, body frame)
    x[13]     T      collective thrust (N), lags the command (motor lag)

Control ``u`` (4,) is the env's rates-mode action ``a[0:4]`` in [-1, 1]:
collective thrust ``MAX_COLLECTIVE_THRUST (u0 + 1) / 2`` (N, body +z) and
body-rate setpoints ``u[1:4] * MAX_BODY_RATES`` (rad/s). The equations and the
numba code are in :mod:`skygrip_agents.control.mppi_kernels`; this module packs the parameters
and wraps one step as a plant for tests and benchmarks.
"""

from __future__ import annotations

import math

import numpy as np

from skygrip_agents.control import mppi_kernels as kern
from skygrip_env import robot_spec as spec

STATE_DIM = kern.STATE_DIM
CONTROL_DIM = kern.CONTROL_DIM
HOVER_ACTION = spec.thrust_to_action(spec.HOVER_THRUST)


def model_params(
    dt: float,
    wind: np.ndarray | None = None,
    external_force: np.ndarray | None = None,
    mass: float = spec.TOTAL_MASS,
) -> np.ndarray:
    """Pack the model parameters for the numba kernels.

    Args:
        dt: step length (s).
        wind: wind velocity estimate (3,), m/s, world frame; default 0.
        external_force: external force estimate (3,), N, world frame; default 0.
        mass: vehicle mass (kg).
    """
    params = np.zeros(kern.PARAMS_SIZE)
    params[kern.P_MASS] = mass
    params[kern.P_GRAVITY] = spec.GRAVITY
    params[kern.P_DT] = dt
    params[kern.P_THRUST_ALPHA] = math.exp(-dt / spec.ROTOR_TIME_CONSTANT)
    params[kern.P_RATE_ALPHA] = math.exp(-dt / spec.RATE_TIME_CONSTANT)
    params[kern.P_MAX_THRUST] = spec.MAX_COLLECTIVE_THRUST
    params[kern.P_MAX_RATES : kern.P_MAX_RATES + 3] = spec.MAX_BODY_RATES
    params[kern.P_DRAG_LINEAR] = spec.DRAG_LINEAR
    params[kern.P_DRAG_QUADRATIC] = spec.DRAG_QUADRATIC
    if wind is not None:
        params[kern.P_WIND : kern.P_WIND + 3] = wind
    if external_force is not None:
        params[kern.P_FORCE : kern.P_FORCE + 3] = external_force
    return params


def lagged_thrust(thrust: float, u0: float, alpha: float) -> float:
    """Collective thrust (N) one step after ``thrust`` under the thrust action ``u0`` in [-1, 1].

    The motor lag of :func:`skygrip_agents.control.mppi_kernels.step` (``alpha`` =
    ``exp(-dt / ROTOR_TIME_CONSTANT)``, ``params[P_THRUST_ALPHA]``), for the
    thrust estimates kept in Python (the planner's, the disturbance observer's).
    It is written out here rather than called from the kernel because the
    kernel is compiled with fastmath (its result may differ in the last bit).
    """
    t_cmd = spec.MAX_COLLECTIVE_THRUST * 0.5 * (u0 + 1.0)
    return t_cmd + alpha * (thrust - t_cmd)


class QuadModel:
    """The internal model as a plant, one state at a time (tests, benchmarks).

    Args:
        dt: step length (s).
        wind: wind velocity (3,), m/s, world frame.
    """

    def __init__(self, dt: float = 0.02, wind: np.ndarray | None = None) -> None:
        self.dt = float(dt)
        self._wind = None if wind is None else np.asarray(wind, dtype=float)
        self._params = model_params(self.dt, self._wind)

    @staticmethod
    def hover_state(position: tuple | np.ndarray = (0.0, 0.0, 1.0), yaw: float = 0.0) -> np.ndarray:
        """State (14,) at rest at ``position`` (m) with heading ``yaw`` (rad)."""
        x = np.zeros(STATE_DIM)
        x[0:3] = position
        x[6] = math.cos(0.5 * yaw)
        x[9] = math.sin(0.5 * yaw)
        x[13] = spec.HOVER_THRUST
        return x

    def step(self, x: np.ndarray, u: np.ndarray, external_force: np.ndarray | None = None) -> np.ndarray:
        """Next state (14,) from ``x`` (14,) under action ``u`` (4,), clipped to [-1, 1].

        ``external_force`` (3,), N, world frame, acts during this step only.
        """
        params = self._params
        if external_force is not None:
            params = params.copy()
            params[kern.P_FORCE : kern.P_FORCE + 3] = external_force
        u = np.clip(np.asarray(u, dtype=float), -1.0, 1.0)
        out = np.empty(STATE_DIM)
        kern.step_array(np.asarray(x, dtype=float), u, params, out)
        return out
