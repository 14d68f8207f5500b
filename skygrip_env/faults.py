"""Faults and sensor imperfections (all off by default; agents are never told).

* ``rotor_efficiency`` (4 thrust multipliers, 0.3-1) from ``rotor_fault_time`` (s):
  loss of effectiveness, applied through the rotor actuators' gains (the reaction
  yaw torque scales with the thrust, as it does on a real motor).
* ``action_latency`` (s): transport delay of the agent's commands, rounded to the
  agent period; the observation's previous action is the command sent.
* ``mass_scale``: airframe mass and inertia multiplier; the env's autopilot keeps
  its nominal tuning (it does not know either).
* ``camera_blackout`` (s): one window per episode, at a uniformly drawn time in
  the episode's first 80%, where RGB is black and depth has no return.
* ``camera_pose_error`` (translation m, rotation deg; std): a per-episode error of
  the camera's mounting (position and orientation on the arm tip).
* ``image_noise_std`` (0-255 scale): Gaussian RGB noise, plus motion blur along
  the image motion that the camera's own rotation makes during a 10 ms exposure.

Random draws come from the env's ``np_random`` and only for faults that are on,
so with every fault off an episode is the same as without this module.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

EXPOSURE = 0.01  # s, exposure time of the motion blur
BLACKOUT_SPAN = 0.8  # blackouts start within this fraction of the episode


@dataclass(frozen=True)
class FaultSettings:
    rotor_efficiency: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    rotor_fault_time: float = 0.0
    action_latency: float = 0.0
    mass_scale: float = 1.0
    camera_blackout: float = 0.0
    camera_pose_error: tuple[float, float] = (0.0, 0.0)
    image_noise_std: float = 0.0

    @property
    def any(self) -> bool:
        return self != FaultSettings()


class Faults:
    """The faults of one env: per-episode draws, command delay, rotor gains, image corruption."""

    def __init__(self, settings: FaultSettings, model: mujoco.MjModel, rotor_ids, body_id: int,
                 camera: str, control_dt: float) -> None:
        self._model = model
        self._rotor_ids = list(rotor_ids)
        self._nominal_gain = model.actuator_gainprm[self._rotor_ids, 0].copy()
        self._camera_id = model.camera(camera).id
        self._nominal_cam = (model.cam_pos[self._camera_id].copy(), model.cam_quat[self._camera_id].copy())
        self._body_id = body_id
        self._nominal_mass = (float(model.body_mass[body_id]), model.body_inertia[body_id].copy())
        self._control_dt = control_dt
        self._queue: collections.deque = collections.deque()
        self._rotor_fault_on = False
        self._blackout = (math.inf, -math.inf)
        self.configure(settings)

    def configure(self, settings: FaultSettings) -> None:
        """Take ``settings`` from the next :meth:`reset` on (fault randomization draws them per
        episode); the mass scale applies at once (the airframe only; the arm keeps its figures)."""
        self.settings = settings
        self._delay_steps = int(round(settings.action_latency / self._control_dt))
        mass, inertia = self._nominal_mass
        self._model.body_mass[self._body_id] = mass * settings.mass_scale if settings.mass_scale != 1.0 else mass
        self._model.body_inertia[self._body_id] = inertia * settings.mass_scale if settings.mass_scale != 1.0 \
            else inertia

    def reset(self, rng: np.random.Generator, first_action: np.ndarray, episode_seconds: float) -> None:
        s, m = self.settings, self._model
        m.actuator_gainprm[self._rotor_ids, 0] = self._nominal_gain
        self._rotor_fault_on = False
        self._queue = collections.deque([first_action.copy()] * self._delay_steps)
        self._blackout = (math.inf, -math.inf)
        if s.camera_blackout > 0.0:
            start = rng.uniform(0.0, max(BLACKOUT_SPAN * episode_seconds - s.camera_blackout, 0.0))
            self._blackout = (start, start + s.camera_blackout)
        pos, quat = self._nominal_cam
        m.cam_pos[self._camera_id], m.cam_quat[self._camera_id] = pos, quat
        translation, rotation_deg = s.camera_pose_error
        if translation > 0.0 or rotation_deg > 0.0:
            m.cam_pos[self._camera_id] = pos + rng.normal(0.0, translation, 3)
            rotvec = rng.normal(0.0, math.radians(rotation_deg), 3)
            error, out = np.zeros(4), np.zeros(4)
            mujoco.mju_axisAngle2Quat(error, rotvec / max(np.linalg.norm(rotvec), 1e-12),
                                      float(np.linalg.norm(rotvec)))
            mujoco.mju_mulQuat(out, quat, error)
            m.cam_quat[self._camera_id] = out

    def command(self, action: np.ndarray, time: float) -> np.ndarray:
        """The action that reaches the vehicle now (``action`` was sent at ``time``)."""
        if not self._rotor_fault_on and time + 1e-9 >= self.settings.rotor_fault_time \
                and self.settings.rotor_efficiency != (1.0, 1.0, 1.0, 1.0):
            self._model.actuator_gainprm[self._rotor_ids, 0] = \
                self._nominal_gain * np.asarray(self.settings.rotor_efficiency)
            self._rotor_fault_on = True
        if self._delay_steps == 0:
            return action
        self._queue.append(action)
        return self._queue.popleft()

    def corrupt(self, rgb: np.ndarray, depth: np.ndarray, data: mujoco.MjData, time: float,
                rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
        """RGB and depth as the imperfect sensor gives them (``rng=None``: no noise drawn)."""
        start, end = self._blackout
        if start <= time < end:
            return np.zeros_like(rgb), np.zeros_like(depth)
        std = self.settings.image_noise_std
        if std <= 0.0 or rng is None:
            return rgb, depth
        image = self._motion_blur(rgb, data).astype(np.float32)
        image += rng.standard_normal(image.shape, dtype=np.float32) * np.float32(std)
        return np.clip(image, 0.0, 255.0).astype(np.uint8), depth

    def _motion_blur(self, rgb: np.ndarray, data: mujoco.MjData) -> np.ndarray:
        """Blur along the image motion of the camera's rotation during the exposure."""
        import cv2

        cam = self._camera_id
        height, width = rgb.shape[:2]
        focal = 0.5 * height / math.tan(math.radians(self._model.cam_fovy[cam]) / 2)
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(self._model, data, mujoco.mjtObj.mjOBJ_CAMERA, cam, velocity, 1)
        wx, wy = velocity[0], velocity[1]  # rad/s about the camera's x (right) and y (up) axes
        du, dv = focal * wy * EXPOSURE, focal * wx * EXPOSURE  # pixels moved during the exposure
        length = math.hypot(du, dv)
        if length < 1.0:
            return rgb
        size = int(math.ceil(length)) | 1
        kernel = np.zeros((size, size), np.float32)
        c = size // 2
        cv2.line(kernel, (int(round(c - du / 2)), int(round(c + dv / 2))),
                 (int(round(c + du / 2)), int(round(c - dv / 2))), 1.0, 1)
        kernel /= max(kernel.sum(), 1e-6)
        return cv2.filter2D(rgb, -1, kernel, borderType=cv2.BORDER_REPLICATE)


class FaultRandomization:
    """Fault randomization's part of the env (a mixin of :class:`~skygrip_env.core.SkyGripEnv`): each
    reset's draw (:mod:`skygrip_env.fault_randomization`) put in force."""

    def _draw_faults(self) -> dict[str, Any] | None:
        """With ``randomize_faults`` on, this episode's fault set (drawn from ``np_random``) put in
        force, the groups that are off at the env's own arguments; None when it is off."""
        if self._fault_distribution is None:
            return None
        drawn = self._fault_distribution.draw(self.np_random)
        base = self.faults
        self._wind.speed = drawn.get("wind_speed", self.wind_speed)
        self._wind.gust_std = drawn.get("gust_std", self.gust_std)
        translation, rotation = base.camera_pose_error
        self._faults.configure(FaultSettings(
            drawn.get("rotor_efficiency", base.rotor_efficiency), drawn.get("rotor_fault_time", base.rotor_fault_time),
            drawn.get("action_latency", base.action_latency), drawn.get("mass_scale", base.mass_scale),
            drawn.get("camera_blackout", base.camera_blackout),
            (drawn.get("camera_translation", translation), drawn.get("camera_rotation", rotation)),
            drawn.get("image_noise_std", base.image_noise_std)))
        self._camera.depth_missing_prob = drawn.get("depth_missing_prob", self.depth_missing_prob)
        return drawn
