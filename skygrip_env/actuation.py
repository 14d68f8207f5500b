"""The PX4-like flight stack: one agent action -> n_substeps of inner loops and physics.

``rates``: collective thrust + body rates -> rate PID + mixer (with the arm's
centre-of-mass pitch trim); ``velocity``: velocity setpoint -> attitude -> rate
cascade -> mixer; ``motors``: rotor thrusts directly. The inner loops run at the
physics rate; the arm servos take the joint targets.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from skygrip_env import robot_spec as spec
from skygrip_env.flight_control import RateController, VelocityController


class FlightStack:
    """Inner loops and substeps of one SkyGrip vehicle in ``model`` / ``data``."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, action_mode: str, physics_dt: float,
                 n_substeps: int, body_id: int) -> None:
        m = model
        self.model, self.data = model, data
        self.action_mode = action_mode
        self.n_substeps = n_substeps
        self.servo_ids = [m.actuator(f"quadrotor/servo{j}").id for j in (1, 2)]
        self.rotor_ids = [m.actuator(f"quadrotor/rotor{j}").id for j in range(4)]
        # Rotational inertia about the body origin with the arm at rest (for the rate loop).
        mujoco.mj_forward(m, data)
        mass_matrix = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, data, mass_matrix)
        self.rate_ctrl = RateController(mass_matrix[3:6, 3:6], physics_dt)
        root = m.body_rootid[body_id]
        rot = data.xmat[body_id].reshape(3, 3)
        self._com_x = float((rot.T @ (data.subtree_com[root] - data.xpos[body_id]))[0])
        self.vel_ctrl = VelocityController(spec.TOTAL_MASS, physics_dt)

    def reset(self, yaw: float) -> None:
        self.vel_ctrl.reset(yaw)

    def _set_com_compensation(self, thrust: float) -> None:
        """Feed the rate loop the pitch torque that cancels ``thrust``'s moment about the CoM.

        The arm's forward bracket puts the centre of mass ``_com_x`` ahead of the thrust
        axis; collective thrust T then pitches the nose down with moment T x_c. The arm
        moves only in the body y-z plane, so x_c is a constant of the airframe and the
        compensation is a fixed trim, as a tuned autopilot carries (roll, which the arm
        does change, is left to the rate loop's integrator).
        """
        self.rate_ctrl.set_feedforward(0.0, -thrust * self._com_x)

    def _inner_loop(self, a: np.ndarray) -> Callable[[], None] | None:
        """The per-substep control of ``action_mode`` for normalized action ``a`` (None: motors)."""
        ctrl, qvel, qpos = self.data.ctrl, self.data.qvel, self.data.qpos
        rotor_thrusts = self.rate_ctrl.rotor_thrusts
        # Setpoints are plain floats (numpy scalars are slower; same values).
        if self.action_mode == "rates":
            thrust = spec.MAX_COLLECTIVE_THRUST * 0.5 * (float(a[0]) + 1.0)
            rate_sp = (a[1:4] * spec.MAX_BODY_RATES).tolist()
            self._set_com_compensation(thrust)
            return lambda: rotor_thrusts(thrust, rate_sp, qvel[3:6].tolist(), ctrl)
        if self.action_mode == "velocity":
            vel_sp = (a[0:3] * spec.MAX_VELOCITY).tolist()
            yaw_rate_sp = float(a[3]) * spec.MAX_YAW_RATE
            command = self.vel_ctrl.command
            self._set_com_compensation(spec.HOVER_THRUST)

            def velocity_loop() -> None:
                thrust_v, rate_v = command(vel_sp, yaw_rate_sp, qvel[0:3].tolist(), qpos[3:7].tolist())
                rotor_thrusts(thrust_v, rate_v, qvel[3:6].tolist(), ctrl)

            return velocity_loop
        ctrl[0:4] = spec.ROTOR_MAX_THRUST * 0.5 * (a[0:4] + 1.0)
        return None

    def step(self, a: np.ndarray,
             contacts: Callable[[mujoco.MjData], tuple[bool, bool]]) -> tuple[bool, bool]:
        """Apply clipped action ``a`` for ``n_substeps`` physics steps.

        Returns (flower contact, room contact) seen at any substep (``contacts`` reads them).
        """
        m, d = self.model, self.data
        servo = a[4:6] * spec.JOINT_RANGE[1]
        d.ctrl[self.servo_ids[0]] = servo[0]
        d.ctrl[self.servo_ids[1]] = servo[1]
        inner = self._inner_loop(a)
        flower = room = False
        # Why one loop with the mode's inner loop bound to a local: this runs n_substeps
        # (10) times per step, and hoisting the mode test and the lookups out of it
        # halves the Python cost per substep.
        mj_step = mujoco.mj_step
        for _ in range(self.n_substeps):
            if inner is not None:
                inner()
            mj_step(m, d)
            if d.ncon:
                f, r = contacts(d)
                flower |= f
                room |= r
        return flower, room
