"""Ground truth and scene control for tools: put the arm camera anywhere, read the flowers' truth.

Env tooling, not an agent: agents see only observations. Used by the
perception benchmark, the detector's dataset generator and the tests, which
render the arm camera from chosen viewpoints instead of flying there. (The env
itself offers :meth:`~skygrip_env.SkyGripEnv.place_flower`,
:meth:`~skygrip_env.SkyGripEnv.place_vehicle`,
:meth:`~skygrip_env.SkyGripEnv.ground_truth_info` and
:meth:`~skygrip_env.SkyGripEnv.observe`.)

* :func:`place_camera` sets the UAV's free joint and the arm joints so that the
  arm camera sits at a world point looking along a world direction (zero
  velocities, ``mj_forward`` run);
* :func:`flower_pollination_point` and :func:`flower_normal` read flower ``i``'s
  ground truth from the env's current ``MjData``;
* :class:`CameraRig` wraps an ``obs_mode="rgbd"`` env with these (tests).

World frame z up, SI units. ``env`` is always the unwrapped SkyGrip env (its
``model`` and ``data`` are read at every call, so a replaced model is seen).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import gymnasium as gym
import mujoco
import numpy as np

from skygrip_env import robot_spec as spec
from skygrip_env.geometry import yaw_quat

ARM_JOINTS = ("quadrotor/arm_joint1", "quadrotor/arm_joint2")
ARM_CAMERA = "quadrotor/arm_camera"


def arm_qpos_addresses(model: mujoco.MjModel) -> list[int]:
    """``qpos`` addresses of the two arm joints."""
    return [int(model.jnt_qposadr[model.joint(name).id]) for name in ARM_JOINTS]


def place_camera(env, cam_pos_world: np.ndarray, look_dir_world: np.ndarray, roll: float = 0.0,
                 arm_q: Sequence[float] = (0.0, 0.0)) -> None:
    """Put the arm camera at ``cam_pos_world`` looking along ``look_dir_world`` (any length).

    The optical axis is the body +x axis for every arm angle (the joints turn
    about x), so the body gets the yaw and pitch of the look direction, body roll
    ``roll`` (rad), and the position that puts the camera (forward kinematics of
    ``arm_q``) at ``cam_pos_world``. Sets ``qpos`` (free joint and arm joints),
    zeroes ``qvel`` and runs ``mj_forward``; nothing else (``ctrl``, the env's
    episode state) is touched.
    """
    model, data = env.model, env.data
    look = np.asarray(look_dir_world, dtype=float)
    look = look / np.linalg.norm(look)
    yaw, pitch = math.atan2(look[1], look[0]), -math.asin(np.clip(look[2], -1.0, 1.0))
    quat = yaw_quat(yaw, roll, pitch)
    r_wb = np.zeros(9)
    mujoco.mju_quat2Mat(r_wb, quat)
    q = np.asarray(arm_q, dtype=float)
    p_bc, _ = spec.camera_pose_in_body(q)
    data.qpos[0:3] = cam_pos_world - r_wb.reshape(3, 3) @ p_bc
    data.qpos[3:7] = quat
    data.qpos[arm_qpos_addresses(model)] = q
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


def flower_pollination_point(env, i: int) -> np.ndarray:
    """World position (3,) of flower ``i``'s pollination site (front centre of its seed disc); a copy."""
    return env.data.site_xpos[env.model.site(f"flower{i}_pollination").id].copy()


def flower_normal(env, i: int) -> np.ndarray:
    """Unit facing normal (3,) of flower ``i`` (its head's +z axis, out of the disc face); a copy."""
    return env.data.xmat[env.model.body(f"flower{i}_head").id].reshape(3, 3)[:, 2].copy()


class CameraRig:
    """An ``obs_mode="rgbd"`` env whose arm camera can be put anywhere (benchmark-style ground truth).

    ``env`` is the wrapped env (reset and close it through this), ``raw`` the
    unwrapped one, ``cam_id`` the arm camera's id. Extra keyword arguments go to
    ``gym.make``.
    """

    def __init__(self, env_id: str = "SkyGrip-Approach-v0", **kwargs) -> None:
        self.env = gym.make(env_id, obs_mode="rgbd", **kwargs)
        self.raw = self.env.unwrapped
        self.cam_id = self.raw.model.camera(ARM_CAMERA).id

    def flower(self, i: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(pollination point, facing normal) of flower ``i``."""
        return flower_pollination_point(self.raw, i), flower_normal(self.raw, i)

    def look(self, cam: np.ndarray, target: np.ndarray, roll: float = 0.0,
             q: Sequence[float] = (0.0, 0.0)) -> dict:
        """Camera at ``cam`` looking at ``target`` (body roll ``roll``, arm ``q``); returns the rgbd obs."""
        place_camera(self.raw, cam, target - cam, roll, q)
        return self.raw.observe()

    def view_flower(self, seed: int, distance: float, azimuth: float, roll: float, q,
                    off: tuple[float, float] = (0.0, 0.0)) -> tuple[dict, np.ndarray, np.ndarray]:
        """Reset with ``seed`` and view flower 0 from ``distance`` m, ``azimuth`` rad off its normal.

        The camera is 0.1 (relative) above the horizontal, aimed at the flower
        shifted by ``off`` x ``distance`` (sideways, up). Returns ``(obs, point, normal)``.
        """
        self.env.reset(seed=seed)
        p, n = self.flower(0)
        c, s = math.cos(azimuth), math.sin(azimuth)
        direction = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1], 0.1])
        cam = p + distance * direction / np.linalg.norm(direction)
        side = np.cross(direction, [0.0, 0.0, 1.0])
        side /= np.linalg.norm(side)
        target = p + distance * (off[0] * side + off[1] * np.array([0.0, 0.0, 1.0]))
        return self.look(cam, target, roll, q), p, n
