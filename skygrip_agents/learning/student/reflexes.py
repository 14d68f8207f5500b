"""The camera-only student's hand-written reflexes: actions it flies without its network.

* :func:`plate_clearance` - how near the end-effector plate is to what the arm camera's depth
  image sees (the plate sits on the camera's link, a fixed box in the camera frame);
* :func:`escape_action` - the clearance reflex's level climb;
* :func:`brake_action` - the track check's level brake;
* :func:`scan_action` - the look-around before the flower is first seen.

All three actions are level: backing off means pitching, which swings the arm's tip
(0.29 m below the body) toward the flower.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from skygrip_env import quat_to_mat, state_layout
from skygrip_env import robot_spec as spec

__all__ = ["BRAKE_STEPS", "PLATE_DEPTH", "REFLEX_CLIMB_RATE", "REFLEX_STEPS", "SCAN_YAW_RATE", "brake_action",
           "escape_action", "plate_clearance", "scan_action"]

_STATE = state_layout("rgbd")
#: rad/s, the yaw rate of the look-around before the first sighting (StudentAgent with ``scan``).
SCAN_YAW_RATE = 0.8
#: m, the plate's front face ahead of the arm camera, along its optical axis (robot_spec).
PLATE_DEPTH = float(spec.EE_OFFSET[0] - spec.CAMERA_OFFSET[0])
#: agent steps (0.5 s at the envs' default 50 Hz) and m/s: the clearance reflex's level climb
#: (StudentAgent with ``clearance_reflex``), restarted by every frame that sees something near.
REFLEX_STEPS, REFLEX_CLIMB_RATE = 25, 1.0
#: agent steps (0.5 s at 50 Hz), 1/s and m/s^2: the track check's level brake, restarted by
#: every frame that fails the check (:func:`brake_action`).
BRAKE_STEPS, _BRAKE_GAIN, _BRAKE_MAX_ACCEL = 25, 4.0, 3.0
_REFLEX_CLIMB_GAIN, _REFLEX_MAX_CLIMB_ACCEL = 10.0, 10.0  # 1/s, m/s^2
_SCAN_LEVEL_GAIN = 8.0  # 1/s, body rate per radian between body z and the wanted thrust axis
_SCAN_DRIFT_GAIN = 1.5  # 1/s, horizontal acceleration per m/s of drift
_SCAN_CLIMB_GAIN = 2.0  # 1/s, vertical acceleration per m/s of climb or sink


def scan_action(state: np.ndarray) -> np.ndarray:
    """The rates action of the look-around (hand-written, not learned): hover level, lean
    against horizontal drift, hold the height, turn at :data:`SCAN_YAW_RATE`, and keep the arm
    where the last action put it. ``state``: the rgbd observation's state (world frame)."""
    return _level_action(state, climb_rate=0.0, yaw_rate=SCAN_YAW_RATE)


def escape_action(state: np.ndarray) -> np.ndarray:
    """The clearance reflex's rates action (hand-written): level, lean against horizontal drift,
    climb at :data:`REFLEX_CLIMB_RATE`, no turn, the arm held. Level because backing off means
    pitching, which swings the arm's tip (0.29 m below the body) toward the flower."""
    return _level_action(state, climb_rate=REFLEX_CLIMB_RATE, yaw_rate=0.0, climb_gain=_REFLEX_CLIMB_GAIN,
                         max_climb_accel=_REFLEX_MAX_CLIMB_ACCEL)


def brake_action(state: np.ndarray) -> np.ndarray:
    """The track check's rates action (hand-written): level, brake the horizontal velocity
    (at most 3 m/s^2, so the lean that brakes swings the arm's tip little), stop any climb or
    sink at once (as the clearance reflex's climb does), no turn, the arm held."""
    return _level_action(state, climb_rate=0.0, yaw_rate=0.0, climb_gain=_REFLEX_CLIMB_GAIN,
                         drift_gain=_BRAKE_GAIN, max_drift_accel=_BRAKE_MAX_ACCEL)


def _level_action(state: np.ndarray, climb_rate: float, yaw_rate: float, climb_gain: float = _SCAN_CLIMB_GAIN,
                  max_climb_accel: float = math.inf, drift_gain: float = _SCAN_DRIFT_GAIN,
                  max_drift_accel: float = math.inf) -> np.ndarray:
    state = np.asarray(state, dtype=float)
    rot = quat_to_mat(state[_STATE.uav_quat])
    v = state[_STATE.uav_vel]
    drift = -drift_gain * v[:2]
    drift *= min(1.0, max_drift_accel / max(float(np.linalg.norm(drift)), 1e-9))
    accel = np.array([drift[0], drift[1], min(-climb_gain * (v[2] - climb_rate), max_climb_accel)])
    wanted = accel + np.array([0.0, 0.0, spec.GRAVITY])  # the thrust direction that gives it
    rates = rot.T @ (_SCAN_LEVEL_GAIN * np.cross(rot[:, 2], wanted / np.linalg.norm(wanted)))
    thrust = spec.TOTAL_MASS * float(np.linalg.norm(wanted)) / max(float(rot[2, 2]), 0.5)
    action = np.empty(6)
    action[0] = spec.thrust_to_action(min(thrust, spec.MAX_COLLECTIVE_THRUST))
    action[1:3] = rates[0:2] / spec.MAX_BODY_RATES[0:2]
    action[3] = yaw_rate / spec.MAX_BODY_RATES[2]
    action[4:6] = state[_STATE.prev_action][4:6]
    return np.clip(action, -1.0, 1.0).astype(np.float32)


def plate_clearance(depth: np.ndarray, rank: int = 5) -> float:
    """Distance (m) from the end-effector plate to what the arm camera's ``depth`` image
    (metric, 0 = no return; (H, W) or (H, W, 1)) sees nearest it: the ``rank``-th smallest
    over the pixels (a few stray noisy pixels do not count), ``inf`` with fewer returns.
    The plate and the camera sit on the same link, the plate centred on the camera's optical
    axis :data:`PLATE_DEPTH` ahead of it, so in the camera frame it is a fixed box and every
    valid pixel is a point of the scene."""
    depth = np.asarray(depth, dtype=np.float32)
    if depth.ndim == 3:  # (H, W, 1), as the observation holds it
        depth = depth[..., 0]
    ray_x, ray_y = _pixel_rays(*depth.shape)
    valid = depth > 0.0
    if int(np.count_nonzero(valid)) < rank:
        return math.inf
    half_y, half_z = spec.PLATE_HALF_SIZE[1], spec.PLATE_HALF_SIZE[2]  # the plate's lateral half sizes
    dx = np.maximum(ray_x * depth - half_y, 0.0)
    dy = np.maximum(ray_y * depth - half_z, 0.0)
    dz = np.maximum(np.maximum(depth - PLATE_DEPTH, PLATE_DEPTH - 2 * spec.PLATE_HALF_SIZE[0] - depth), 0.0)
    dist = np.where(valid, dx * dx + dy * dy + dz * dz, np.inf).ravel()
    return float(np.sqrt(np.partition(dist, rank - 1)[rank - 1]))


@functools.lru_cache(maxsize=8)
def _pixel_rays(height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """|x| / z and |y| / z of each pixel's ray in the camera frame (pinhole, principal point centred)."""
    k = spec.camera_intrinsics(width, height)
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    return np.abs(u + 0.5 - k[0, 2]) / k[0, 0], np.abs(v + 0.5 - k[1, 2]) / k[1, 1]


