"""Scene control and ground truth of a SkyGrip env, for tests and tools (never for agents).

Agents see observations only. Tools that render chosen viewpoints, probe
surfaces or check what an observation holds use these methods instead of the
env's internals. Each acts between steps and leaves the episode's clock, hold
and RNG as they are (``observe`` in rgbd mode draws depth noise).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from skygrip_env import robot_spec as spec
from skygrip_env import scene
from skygrip_env.episode import FlowerPose
from skygrip_env.errors import ConfigError, check_range


class SceneControl:
    """Mixed into :class:`~skygrip_env.SkyGripEnv`."""

    @property
    def flowers(self) -> tuple[FlowerPose, ...]:
        """Ground truth: this episode's flowers (flower 0 carries the task's target)."""
        return tuple(self._flowers)

    def place_flower(self, index: int, pose: FlowerPose) -> None:
        """Scene control for tests and tools: move flower ``index`` to ``pose`` now.

        The task's target is not moved with it. Call between steps.
        """
        count = self._scene_flowers()
        if not 0 <= index < count:
            raise ConfigError(f"index={index!r} is out of range; allowed: 0..{count - 1}")
        check_range("head_radius", pose.head_radius, scene.HEAD_RADIUS_MIN, scene.HEAD_RADIUS_MAX)
        check_range("disc_center z", pose.disc_center[2], scene.BASE_TOP + scene.HEAD_RADIUS_MAX,
                    scene.HEAD_HEIGHT_MAX)
        self._flowers[index] = pose
        self._place_flower(index, pose)
        mujoco.mj_kinematics(self.model, self.data)

    def set_target(self, position, normal=None) -> None:
        """Scene control for tests and tools: move the task's target (world, m; unit normal)."""
        position = np.asarray(position, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ConfigError(f"position={position.tolist()!r} must be 3 finite numbers (m)")
        self._target_pos = position.copy()
        if normal is not None:
            normal = np.asarray(normal, dtype=float)
            self._target_normal = normal / np.linalg.norm(normal)

    @property
    def camera_started(self) -> bool:
        """Whether the arm camera's GL context exists (it is made at the first rgbd render, per process)."""
        return self._camera.started

    def observe(self):
        """The observation of the current state, as :meth:`step` would return it.

        For tools that placed the camera or the vehicle themselves; in rgbd mode it
        renders (and draws depth noise from the env's RNG).
        """
        return self._get_obs()

    def place_vehicle(self, pos, quat=(1.0, 0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0), rate=(0.0, 0.0, 0.0),
                      arm_q=(0.0, 0.0), rotor_thrust: float = spec.HOVER_THRUST / 4) -> None:
        """Scene control for tests and tools: teleport the vehicle now.

        World position (m), orientation (wxyz, normalized here), world velocity (m/s),
        body rates (rad/s) and arm joints at rest at ``arm_q`` (rad, servo targets
        too); every rotor spun to ``rotor_thrust`` (N, motor lag state included).
        Call between steps; the episode's clock and hold are not touched.
        """
        m, d = self.model, self.data
        quat = np.asarray(quat, dtype=float)
        d.qpos[0:3] = pos
        d.qpos[3:7] = quat / np.linalg.norm(quat)
        d.qvel[:] = 0.0
        d.qvel[0:3] = vel
        d.qvel[3:6] = rate
        d.qpos[self._arm_qadr] = arm_q
        d.ctrl[self._flight.servo_ids] = arm_q
        d.ctrl[self._flight.rotor_ids] = rotor_thrust
        d.act[m.actuator_actadr[self._flight.rotor_ids]] = rotor_thrust
        mujoco.mj_forward(m, d)

    def ground_truth_info(self) -> dict[str, Any]:
        """The ``info`` of the current state (errors, clearance, poses) without stepping.

        For tests and tools that placed the robot or a flower themselves; contact is
        only detected by :meth:`step`, so ``flower_contact`` reads False here.
        """
        mujoco.mj_kinematics(self.model, self.data)
        return self._get_info(flower_contact=False, reason=None)

