"""MPPI's settings: the planner's figures (MuJoCo-MPC vocabulary) and the weights of its named residuals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skygrip_agents.common.settings import Settings, flag, instance, integer, optional, real, reals, setting
from skygrip_agents.common.validation import below, check_real
from skygrip_agents.control import mppi_kernels as kern
from skygrip_agents.control.quad_model import CONTROL_DIM, HOVER_ACTION
from skygrip_env import ConfigError

__all__ = ["MPPIConfigError", "MPPICost", "MPPISettings"]


class MPPIConfigError(ConfigError):
    """An MPPI setting or cost weight is out of its allowed range."""


_WEIGHT = real(0.0, 1e6)


@dataclass(frozen=True)
class MPPICost(Settings):
    """Weights of the named residuals, ``S = sum_t l(x_t, u_t) + terminal``.

    Running ``l``: ``position |p - p_g|^2`` (1/m^2), ``velocity |v - v_g|^2``,
    ``tilt (1 - R_zz)``, ``yaw (1 - cos(psi - psi_g))`` (level flight),
    ``body_rate |omega|^2``, ``thrust (u0 - u0_hover)^2``, ``rate_command
    |u[1:4]|^2``, ``smoothness |u_t - u_{t-1}|^2``. Terminal:
    ``terminal_position |p_H - p_g|^2 + terminal_velocity |v_H - v_g|^2``.
    Barriers (while :meth:`~skygrip_agents.control.MPPI.set_barrier` gave a plane):
    ``ee_barrier max(0, ee_margin - d_ee)^2 + body_barrier max(0, body_margin - d_body)^2``
    with ``d`` the distance in front of the flower's plane (see
    :mod:`skygrip_agents.control.mppi_kernels`), the approach barrier
    ``approach_barrier max(0, -n.v - approach_rate (d_ee - ee_margin))^2`` (the body closes
    in on the plane no faster than ``approach_rate`` times the end-effector's clearance),
    and the yaw weight raised by ``barrier_yaw`` and the position weight by
    ``barrier_position``; all times the barrier's scale.
    """

    error = MPPIConfigError

    position: float = setting(50.0, _WEIGHT, "1/m^2, position error")
    velocity: float = setting(2.0, _WEIGHT, "s^2/m^2, velocity error")
    tilt: float = setting(1.0, _WEIGHT, "1 - R_zz, tilt from level")
    yaw: float = setting(2.0, _WEIGHT, "1 - cos(psi - psi_g), heading error")
    body_rate: float = setting(0.05, _WEIGHT, "s^2/rad^2, body rates")
    thrust: float = setting(0.5, _WEIGHT, "thrust action's distance from hover")
    rate_command: float = setting(0.05, _WEIGHT, "rate actions")
    smoothness: float = setting(1.0, _WEIGHT, "change of the action between steps")
    terminal_position: float = setting(400.0, _WEIGHT, "1/m^2, position error at the horizon")
    terminal_velocity: float = setting(20.0, _WEIGHT, "s^2/m^2, velocity error at the horizon")
    ee_barrier: float = setting(1e5, _WEIGHT, "1/m^2, end-effector plate nearer the flower's plane than ee_margin")
    ee_margin: float = setting(0.025, _WEIGHT, "m, the plate's clearance the barrier keeps")
    body_barrier: float = setting(1e5, _WEIGHT, "1/m^2, body nearer the flower's plane than body_margin")
    body_margin: float = setting(0.10, _WEIGHT, "m, the body's clearance the barrier keeps")
    approach_barrier: float = setting(300.0, _WEIGHT, "s^2/m^2, closing on the plane faster than approach_rate "
                                                      "x the plate's clearance")
    approach_rate: float = setting(3.0, _WEIGHT, "1/s, closing speed allowed per m of the plate's clearance")
    barrier_yaw: float = setting(8.0, _WEIGHT, "heading weight added under the barriers (turning away would "
                                               "buy clearance and reach the arm sideways)")
    barrier_position: float = setting(0.0, _WEIGHT, "1/m^2, position weight added under the barriers (their "
                                                    "one-sided pull biases the plan away)")

    def as_array(self) -> np.ndarray:
        """Weights packed in the layout of :mod:`skygrip_agents.control.mppi_kernels` (``W_*``)."""
        w = np.zeros(kern.WEIGHTS_SIZE)
        w[kern.W_POS], w[kern.W_VEL], w[kern.W_TILT] = self.position, self.velocity, self.tilt
        w[kern.W_YAW], w[kern.W_RATE], w[kern.W_THRUST] = self.yaw, self.body_rate, self.thrust
        w[kern.W_CTRL_RATE], w[kern.W_SMOOTH] = self.rate_command, self.smoothness
        w[kern.W_TERM_POS], w[kern.W_TERM_VEL] = self.terminal_position, self.terminal_velocity
        w[kern.W_HOVER_ACTION] = HOVER_ACTION
        w[kern.W_EE_BARRIER], w[kern.W_EE_MARGIN] = self.ee_barrier, self.ee_margin
        w[kern.W_BODY_BARRIER], w[kern.W_BODY_MARGIN] = self.body_barrier, self.body_margin
        w[kern.W_APPROACH_BARRIER], w[kern.W_APPROACH_RATE] = self.approach_barrier, self.approach_rate
        return w


_ACTIONS = [(-1.0, 1.0)] * CONTROL_DIM


@dataclass(frozen=True)
class MPPISettings(Settings):
    """Planner settings (MuJoCo-MPC vocabulary); controls are [thrust, roll, pitch, yaw rate] actions."""

    error = MPPIConfigError

    horizon: int = setting(30, integer(1, 1000), "planning steps")
    num_samples: int = setting(1024, integer(2, 1 << 20), "sampled trajectories per solve (sample 0 is the plan)")
    timestep: float = setting(0.02, real(1e-4, 1.0), "s, planner step; also the assumed time between calls")
    temperature: float = setting(6.0, real(1e-9, 1e9), "lambda of the softmax weights, cost units")
    noise_std: tuple[float, float, float, float] = setting(
        (0.08, 0.2, 0.2, 0.15), reals([(0.0, 2.0)] * CONTROL_DIM), "exploration std per control, action units")
    noise_correlation: float = setting(0.7, real(0.0, below(1.0), "0 to < 1"),
                                       "AR(1) coefficient of the noise between steps (0: white)")
    control_low: tuple[float, float, float, float] = setting((-1.0,) * CONTROL_DIM, reals(_ACTIONS),
                                                             "action lower limits")
    control_high: tuple[float, float, float, float] = setting((1.0,) * CONTROL_DIM, reals(_ACTIONS),
                                                              "action upper limits (>= control_low)")
    seed: int | None = setting(0, optional(integer(0, (1 << 63) - 1)), "noise seed (None: OS entropy)")
    feedback: bool = setting(False, flag(), "compute the Feedback-MPPI gain on each solve")
    feedback_weight_fraction: float = setting(0.999, real(0.0, 1.0),
                                              "differentiate the heaviest rollouts carrying this share of "
                                              "the weight")
    feedback_max_samples: int = setting(128, integer(1, 1 << 20), "at most this many rollouts differentiated")
    cost: MPPICost = setting(None, instance(MPPICost), "residual weights", factory=MPPICost)

    def check(self) -> None:
        for i, (lo, hi) in enumerate(zip(self.control_low, self.control_high, strict=True)):
            check_real(f"MPPISettings.control_high[{i}]", hi, float(lo), 1.0)
