"""The arm's command: IK of the target from the UAV's actual pose, plus an integrator.

MPPI brings the UAV to the standoff; the arm takes up the residual. Each step
the target goes into the body frame with the full measured attitude and through
the closed-form IK (:func:`skygrip_agents.control.ik.arm_correction`). The joint servos
droop under gravity, so the measured angles settle short of the command; an
integrator on the joint error (``q_des - q``) adds the missing offset.
"""

from __future__ import annotations

import numpy as np

from skygrip_agents.control.ik import arm_correction
from skygrip_agents.expert.fsm import Mode
from skygrip_agents.expert.guidance import Target
from skygrip_env import robot_spec as spec

__all__ = ["INTEGRAL_LIMIT", "ArmController"]

#: rad, bound on the integrator's offset, so that a stuck arm (a joint at its limit, a
#: target out of reach) cannot wind it up without end.
INTEGRAL_LIMIT = 0.2

# The arm reaches for the target only once the UAV is at the standoff; elsewhere it is held straight.
_REACHING = (Mode.ALIGN, Mode.HOLD, Mode.DONE)


class ArmController:
    """Joint commands (rad) of the 2R arm.

    Args:
        integral_gain: joint-error integrator gain, 1/s.
        control_dt: time between calls, s.
    """

    def __init__(self, integral_gain: float, control_dt: float) -> None:
        self.integral_gain = float(integral_gain)
        self.control_dt = float(control_dt)
        self.reset()

    def reset(self) -> None:
        """Empty the integrator."""
        self._integral = np.zeros(2)

    def command(self, mode: Mode, target: Target | None, p: np.ndarray, quat: np.ndarray,
                arm_q: np.ndarray) -> np.ndarray:
        """Joint setpoints (2,), rad, inside ``JOINT_RANGE``.

        Args:
            mode: the FSM's mode; the arm reaches only in ALIGN, HOLD and DONE.
            target: the end-effector's target (world, m), or None.
            p: UAV position (3,), m, world.
            quat: UAV attitude wxyz (body -> world).
            arm_q: measured joint angles (2,), rad.
        """
        if target is None or mode not in _REACHING:
            self._integral[:] = 0.0
            return np.zeros(2)
        q_des = arm_correction(target.position, p, quat, q_ref=arm_q)
        self._integral += self.integral_gain * (q_des - arm_q) * self.control_dt
        self._integral = np.clip(self._integral, -INTEGRAL_LIMIT, INTEGRAL_LIMIT)
        return np.clip(q_des + self._integral, *spec.JOINT_RANGE)
