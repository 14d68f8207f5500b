"""RECOVER's reflex: the climb the expert flies outside MPPI, and the arm's swing aside during it.

When the FSM goes to RECOVER near a flower, backing straight out means pitching nose-up,
which swings the arm's tip (``ARM_HANG`` below the body) toward the flower; resisting a
push toward it takes a lean that does the same. RECOVER therefore climbs first, and the
climb is a reflex rather than a plan (``ExpertSettings.escape_accel``):

* :meth:`RecoverReflex.climb_command` - a rates command: body rates toward an attitude
  level but for the lean away from the flower that the plate's clearance affords
  (:meth:`RecoverReflex.affordable_lean`), no yaw rate, and the thrust whose vertical share,
  less the disturbance estimate's, tracks a climb rate that arrives at rest;
* :meth:`RecoverReflex.swing` - while the climb starts with the plate in front of the
  flower's face, joint 1 swings ``ExpertSettings.escape_swing`` toward the side of the target
  the plate is on: both joints turn about the body's x, which faces the flower, so the plate
  moves across the face rather than toward it, where the climb alone sweeps it up across
  the head. The side is chosen once and held until :meth:`RecoverReflex.release`.

World frame z up, SI units; ``x`` is MPPI's model state (:mod:`skygrip_agents.control.quad_model`).
"""

from __future__ import annotations

import numpy as np

from skygrip_agents.expert.guidance import ARM_HANG, WEIGHT, Target, flower_surface, push_toward
from skygrip_agents.expert.settings import ExpertSettings
from skygrip_env import quat_to_mat
from skygrip_env import robot_spec as spec

__all__ = ["CLIMB_DONE", "RecoverReflex"]

#: m: the climb left below which MPPI flies again (the reflex is done).
CLIMB_DONE = 0.01
_LEVEL_GAIN = 10.0  # 1/s, body rate per radian of tilt in the level climb
# The climb rate (m/s) and braking (m/s^2) toward its height, and the climb rate's gain (1/s).
_CLIMB_RATE, _CLIMB_BRAKE, _CLIMB_GAIN = 1.5, 4.0, 8.0
_ESCAPE_MARGIN = 0.015  # m, end-effector clearance the climb keeps when it leans
# m: the swing starts while the end-effector is within _SWING_REACH of its target across the
# flower's normal (a head's radius, <= 0.15 m, the plate's half side and a margin) and within
# _SWING_AXIAL of the flower's plane along it.
_SWING_REACH, _SWING_AXIAL = 0.20, 0.08


class RecoverReflex:
    """RECOVER's level climb and the arm's swing aside (see the module docstring).

    Args:
        settings: the expert's settings (``escape_accel``, ``escape_swing``, ``standoff``,
            ``free_space_target``).
    """

    def __init__(self, settings: ExpertSettings) -> None:
        self.settings = settings
        self.reset()

    def reset(self) -> None:
        """No swing side chosen."""
        self.swing_side = 0.0  # +1 / -1: toward body +y / -y; 0: none

    def release(self) -> None:
        """The climb is over: the next one chooses its swing side afresh."""
        self.swing_side = 0.0

    def climb_command(self, x: np.ndarray, climb: float, target: Target | None, ee: np.ndarray,
                      external_force: np.ndarray) -> np.ndarray:
        """Rates command (4,) in [-1, 1] of the climb ``climb`` (m) up: body rates (10/s on the tilt
        error) toward an attitude level but for :meth:`affordable_lean` away from the flower
        (level without a ``target``), no yaw rate, and the thrust whose vertical share, less the
        ``external_force`` estimate's (N, world), tracks a climb rate that arrives at rest (up to
        ``escape_accel``, braking at 4 m/s^2, at most 1.5 m/s). ``ee``: the end-effector (m, world)."""
        rot = quat_to_mat(x[6:10])
        up = np.array([0.0, 0.0, 1.0])
        wanted = up
        if target is not None:
            normal = target.normal
            lean = self.affordable_lean(target, ee, external_force)
            away = normal - normal[2] * up
            if lean > 0.0 and np.linalg.norm(away) > 1e-6:
                wanted = up + np.tan(lean) * away / np.linalg.norm(away)
                wanted /= np.linalg.norm(wanted)
        tilt_axis = np.cross(rot[:, 2], wanted)  # world, rotates body z toward the wanted one
        rates = rot.T @ (_LEVEL_GAIN * tilt_axis)
        cos_tilt = max(float(rot[2, 2]), 0.5)
        rate = min(_CLIMB_RATE, np.sqrt(2.0 * _CLIMB_BRAKE * climb))
        accel = float(np.clip(_CLIMB_GAIN * (rate - x[5]), -_CLIMB_BRAKE, self.settings.escape_accel))
        lift = spec.TOTAL_MASS * (spec.GRAVITY + accel) - external_force[2]
        thrust = float(np.clip(lift / cos_tilt, 0.0, spec.MAX_COLLECTIVE_THRUST))
        u = np.empty(4)
        u[0] = spec.thrust_to_action(thrust)
        u[1:3] = rates[0:2] / spec.MAX_BODY_RATES[0:2]
        u[3] = 0.0
        return np.clip(u, -1.0, 1.0)

    def affordable_lean(self, target: Target, ee: np.ndarray, external_force: np.ndarray) -> float:
        """Lean (rad) away from the flower for the climb: what resists the ``external_force``
        estimate's push toward it, at most what swings the arm's tip (``ARM_HANG`` below the body)
        to 1.5 cm of the flower's plane from where the end-effector ``ee`` (m, world) is."""
        needed = np.arctan2(push_toward(external_force, target.normal), WEIGHT)
        clearance = float(np.dot(ee - flower_surface(target, self.settings.standoff), target.normal))
        room = max(0.0, clearance - _ESCAPE_MARGIN) / -ARM_HANG
        return float(min(needed, np.arcsin(min(room, 1.0))))

    def swing(self, q_des: np.ndarray, ee: np.ndarray, quat: np.ndarray, target: Target | None) -> np.ndarray:
        """The arm's setpoint (rad) during the climb: joint 1 at ``escape_swing`` toward the side
        of ``target`` the end-effector ``ee`` (m, world) is on (body y, attitude ``quat`` wxyz),
        chosen when the plate starts in front of the flower within ``_SWING_REACH`` across its
        normal and ``_SWING_AXIAL`` along it and held until :meth:`release`; otherwise ``q_des``."""
        swing = self.settings.escape_swing
        if swing == 0.0 or target is None or self.settings.free_space_target:
            return q_des
        if self.swing_side == 0.0:
            rel = ee - target.position
            across = rel - float(np.dot(rel, target.normal)) * target.normal
            axial = float(np.dot(ee - flower_surface(target, self.settings.standoff), target.normal))
            if float(np.linalg.norm(across)) > _SWING_REACH or axial > _SWING_AXIAL:
                return q_des
            self.swing_side = 1.0 if float(quat_to_mat(quat)[:, 1] @ across) >= 0.0 else -1.0
        return np.array([self.swing_side * swing, 0.0])
