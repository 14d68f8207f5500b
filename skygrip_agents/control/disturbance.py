"""External-force (disturbance) observer: what pushes the UAV that the model does not know.

Wind, gusts and model error show up as the planner's internal model missing the
measured velocity. Each step the observer replays the last step on the model
(:class:`~skygrip_agents.control.quad_model.QuadModel`, with the current estimate
applied) and low-pass filters the force that explains the miss::

    f <- f + g_k * m (v_measured - v_predicted) / dt,    |f| <= max_force

with ``g_k = max(gain, 1 / k)`` at the k-th step after a reset: the running mean of the
misses until that reaches the steady ``gain``, so a push present from the first step
is in the estimate at once instead of after ~1 / gain steps.

World frame, N. The estimate goes to MPPI's model (``MPPI.external_force``), so
the plans lean into the wind instead of trailing it. The model also needs the
collective thrust, which the observation lacks: the observer runs the motor lag
on the thrust commands it is shown (:func:`~skygrip_agents.control.quad_model.lagged_thrust`).
"""

from __future__ import annotations

import math

import numpy as np

from skygrip_agents.control.quad_model import QuadModel, lagged_thrust
from skygrip_env import robot_spec as spec

__all__ = ["DisturbanceObserver"]


class DisturbanceObserver:
    """Low-pass external-force estimate from the internal model's velocity miss.

    Args:
        control_dt: time between :meth:`update` calls, s.
        gain: fraction of the per-step force miss taken in each step, [0, 1].
        max_force: bound on the estimate's norm, N.

    Per control step: ``update(x)`` with the measured model state, then
    ``record(x, u)`` with the rates-mode command ``u`` (4,) sent from it.
    """

    def __init__(self, control_dt: float, gain: float, max_force: float) -> None:
        self.control_dt = float(control_dt)
        self.gain = float(gain)
        self.max_force = float(max_force)
        self._model = QuadModel(self.control_dt)
        self._thrust_alpha = math.exp(-self.control_dt / spec.ROTOR_TIME_CONSTANT)
        self.reset()

    def reset(self) -> None:
        """Forget the estimate and the last step (no disturbance carries over between episodes)."""
        self._force = np.zeros(3)
        self._thrust = spec.HOVER_THRUST  # N, collective thrust estimate (motor lag)
        self._last_x: np.ndarray | None = None
        self._last_u: np.ndarray | None = None
        self._updates = 0  # steps replayed since the reset

    @property
    def thrust(self) -> float:
        """Collective thrust estimate (N) during the last step (the motor lag on the commands shown)."""
        return float(self._thrust)

    @property
    def force(self) -> np.ndarray:
        """External force estimate (3,), N, world frame."""
        return self._force.copy()

    def update(self, x: np.ndarray) -> np.ndarray:
        """Take in the measured state ``x`` (13,) ``[p, v, q wxyz, omega]``; returns the estimate (N).

        The first call after :meth:`reset` has no step to replay and returns zeros.
        """
        if self._last_x is None:
            return self._force.copy()
        x_prev = np.append(self._last_x, self._thrust)  # the thrust during the last step
        self._thrust = lagged_thrust(self._thrust, self._last_u[0], self._thrust_alpha)
        predicted = self._model.step(x_prev, self._last_u, self._force)
        miss = spec.TOTAL_MASS * (x[3:6] - predicted[3:6]) / self.control_dt  # N, velocity miss as force
        self._updates += 1
        gain = max(self.gain, 1.0 / self._updates)  # the running mean of the misses until it reaches `gain`
        self._force = self._force + gain * miss
        norm = np.linalg.norm(self._force)
        if norm > self.max_force:
            self._force *= self.max_force / norm
        return self._force.copy()

    def record(self, x: np.ndarray, u: np.ndarray) -> None:
        """Remember the state ``x`` (13,) and the command ``u`` (4,) sent from it, for the next update."""
        self._last_x, self._last_u = x, u

    def replace_command(self, u: np.ndarray) -> None:
        """The command actually sent from the last recorded state, if it was not the one recorded."""
        self._last_u = np.asarray(u, dtype=float)
