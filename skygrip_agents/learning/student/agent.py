"""The camera-only student as an agent: its network's estimate, a world-frame track, and its reflexes.

Running, perception's estimate of the target (heading frame) goes to control; a student
trained with ``track`` keeps the target in the world frame across frames. The clearance
reflex and the track check (:mod:`~skygrip_agents.learning.student.reflexes`) take over
where the depth image says the plate is in danger.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from skygrip_agents.common.agent import SB3Predict
from skygrip_agents.learning.networks import require_torch
from skygrip_agents.learning.policy_files import load_policy
from skygrip_agents.learning.student.preprocess import preprocess
from skygrip_agents.learning.student.reflexes import (
    BRAKE_STEPS,
    REFLEX_STEPS,
    brake_action,
    escape_action,
    plate_clearance,
    scan_action,
)
from skygrip_agents.learning.student.settings import StudentSettings
from skygrip_agents.perception import project
from skygrip_env import ConfigError, state_layout, yaw_of_quat
from skygrip_env import robot_spec as spec

__all__ = ["REFLEX_TIME_TO_CONTACT", "TRACK_CHECK_BEYOND", "TRACK_CHECK_GAP", "TRACK_CHECK_NEAR",
           "TRACK_CHECK_RANGE", "TRACK_CHECK_UNSEEN", "StudentAgent", "aim_target_short"]

_STATE = state_layout("rgbd")
#: s, the clearance reflex also fires when the plate would reach what it sees within this time
#: at the rate the clearance is closing (StudentAgent with ``clearance_reflex``).
REFLEX_TIME_TO_CONTACT = 0.15
#: m, the track check (StudentAgent with ``track_check``) brakes when depth sees something
#: within TRACK_CHECK_NEAR of the plate while the track puts the target TRACK_CHECK_GAP farther
#: than that; when the track's target is in view within TRACK_CHECK_RANGE of the camera and
#: the depth there (the nearest return of a 7 x 7 patch) lies TRACK_CHECK_BEYOND behind it;
#: or when the track's target is within TRACK_CHECK_UNSEEN of the end-effector but out of view.
TRACK_CHECK_NEAR, TRACK_CHECK_GAP, TRACK_CHECK_RANGE, TRACK_CHECK_BEYOND = 0.3, 0.25, 0.5, 0.25
TRACK_CHECK_UNSEEN = 0.2


class StudentAgent(SB3Predict):
    """A trained student (``policy.pt`` with ``policy: cnn``) as an evaluate.py agent, rgbd observations.

    A student trained with ``track`` (its perception also says whether the flower is in
    view) keeps the target in the world frame: each frame that sees the flower moves the
    track toward the frame's estimate (taken to the world with the state's end-effector
    position and heading) by ``max(track_gain, 1 / k)`` at the ``k``-th sighting, a running
    mean that settles to an exponential one; frames that do not see it leave the track as
    it was, and control reads the track. Without a sighting yet, control reads the frame's
    own estimate. (The flower does not move; the vehicle's own pose is in the state.)

    Settings of the policy file (:class:`~skygrip_agents.learning.student.StudentSettings`) change
    what it does, not its weights: ``hold_margin`` (m)
    feeds control the target moved that far out along its normal (:func:`aim_target_short`), and
    ``clearance_reflex`` (m) makes it climb, level, for :data:`REFLEX_STEPS` steps
    (:func:`escape_action`) when its depth image shows something within that distance of the
    end-effector plate, or closing on it within :data:`REFLEX_TIME_TO_CONTACT`
    (:func:`plate_clearance`). ``track_check`` (a track-keeping student) makes it brake, level
    (:func:`brake_action`), for :data:`BRAKE_STEPS` steps whenever its depth image contradicts
    its track: something within :data:`TRACK_CHECK_NEAR` of the plate while the track puts
    the target :data:`TRACK_CHECK_GAP` farther; the track's target in view within
    :data:`TRACK_CHECK_RANGE` of the camera with the depth there :data:`TRACK_CHECK_BEYOND`
    behind it (the camera sees past the flower); or the track's target within
    :data:`TRACK_CHECK_UNSEEN` of the end-effector but outside the image (a flower that near
    is in view when the track is right). Once the track is wrong, control would fly the vehicle
    into whatever is really there; braking trades the episode for the flower's safety.

    Loaded from a file (evaluation), it sets torch to one thread in its process: the
    per-step cost is quoted on one core, and evaluate.py's workers each take a core.
    """

    def __init__(self, path: Path | str | None = None, *, policy=None,
                 settings: StudentSettings | Mapping[str, Any] | None = None) -> None:
        torch = require_torch()
        if policy is None:
            policy, settings = load_policy(Path(path))
            torch.set_num_threads(1)
        self.policy = policy.eval()
        self.settings = settings if isinstance(settings, StudentSettings) else StudentSettings.of(settings or {})
        self.track = bool(getattr(self.policy, "visibility", False))
        if self.settings.track_check and not self.track:
            raise ConfigError("track_check=True needs a student that keeps a track (trained with track=True)")
        self.track_gain = self.settings.track_gain
        self.scan = self.track and self.settings.scan
        self.hold_margin = self.settings.hold_margin
        self.clearance_reflex = self.settings.clearance_reflex
        self.track_check = self.settings.track_check
        self._torch = torch
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self._position = self._normal = None  # the world-frame track
        self._sightings = 0
        self._escape = 0  # steps of the clearance reflex's climb left
        self._clearance: float | None = None  # m, the plate's depth clearance at the last step
        self._brake = 0  # steps of the track check's brake left

    def act(self, obs) -> np.ndarray:
        rgb, depth, state = preprocess(obs)
        t = self._torch
        with t.no_grad():
            batch = (t.as_tensor(rgb)[None], t.as_tensor(depth)[None], t.as_tensor(state)[None])
            target, logit = self.policy.perceive_seen(*batch)
            if self.track:
                tracked = self._follow(target[0].numpy(), float(logit[0]), np.asarray(obs["state"], float))
                if self.scan and self._position is None:  # not seen yet: look around
                    return scan_action(obs["state"])
                target = t.as_tensor(tracked)[None]
            needed = self.clearance_reflex or self.track_check
            clearance = plate_clearance(obs["depth"]) if needed else math.inf
            if self.clearance_reflex and self._reflex(clearance):  # something is at the plate
                return escape_action(obs["state"])
            checked = self.track_check and self._position is not None
            if checked and self._contradicted(obs, tracked, clearance):  # depth contradicts the track
                return brake_action(obs["state"])
            if self.hold_margin:
                target = t.as_tensor(aim_target_short(target[0].numpy(), self.hold_margin))[None]
            action = self.policy.control(batch[2], target)
        return action[0].numpy()

    def _reflex(self, clearance: float) -> bool:
        """Whether the clearance reflex climbs this step: the plate is within ``clearance_reflex``
        of what the depth image sees (``clearance``, m: :func:`plate_clearance`), or closing on it
        within :data:`REFLEX_TIME_TO_CONTACT` (the clearance's change since the last step, at the
        envs' default 50 Hz); once fired, it climbs for :data:`REFLEX_STEPS` steps."""
        closing = 0.0 if self._clearance is None or not math.isfinite(clearance + self._clearance) \
            else (self._clearance - clearance) / 0.02
        self._clearance = clearance
        if clearance < self.clearance_reflex or clearance < REFLEX_TIME_TO_CONTACT * closing:
            self._escape = REFLEX_STEPS
        if self._escape > 0:
            self._escape -= 1
            return True
        return False

    def _contradicted(self, obs, target: np.ndarray, clearance: float) -> bool:
        """Whether the track check brakes this step: depth contradicts the track (``target``,
        heading frame): the track puts the flower farther than something the camera sees near
        the plate (``clearance``, m: :func:`plate_clearance`), the camera sees past where the
        track puts it, or the track puts it near but out of view (:data:`TRACK_CHECK_NEAR`);
        once fired, it brakes for :data:`BRAKE_STEPS` steps."""
        depth = np.asarray(obs["depth"], dtype=np.float32)
        depth = depth[..., 0] if depth.ndim == 3 else depth
        distance = float(np.linalg.norm(target[:3]))
        fired = clearance < TRACK_CHECK_NEAR and distance - clearance > TRACK_CHECK_GAP
        if not fired:
            state = np.asarray(obs["state"], dtype=float)
            height, width = depth.shape
            u, v, z = project(self._position, state, spec.camera_intrinsics(width, height))
            seen = z > 0.02 and 0 <= u < width and 0 <= v < height
            if seen and z < TRACK_CHECK_RANGE:
                patch = depth[max(int(v) - 3, 0):int(v) + 4, max(int(u) - 3, 0):int(u) + 4]
                returns = patch[patch > 0.0]
                fired = returns.size > 0 and float(returns.min()) - z > TRACK_CHECK_BEYOND
            fired = fired or (not seen and distance < TRACK_CHECK_UNSEEN)
        if fired:
            self._brake = BRAKE_STEPS
        if self._brake > 0:
            self._brake -= 1
            return True
        return False

    def _follow(self, estimate: np.ndarray, logit: float, world_state: np.ndarray) -> np.ndarray:
        """The target control reads (heading frame, as ``estimate``) after this frame's update."""
        yaw = yaw_of_quat(world_state[_STATE.uav_quat])
        c, s = math.cos(yaw), math.sin(yaw)
        to_world = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        ee = world_state[_STATE.ee_pos]
        if logit > 0.0:  # in view (probability > 0.5)
            position, normal = ee + to_world @ estimate[:3], to_world @ estimate[3:]
            self._sightings += 1
            if self._position is None:
                self._position, self._normal = position, normal
            else:
                gain = max(self.track_gain, 1.0 / self._sightings)
                self._position = self._position + gain * (position - self._position)
                self._normal = self._normal + gain * (normal - self._normal)
        if self._position is None:
            return estimate
        normal = self._normal / max(float(np.linalg.norm(self._normal)), 1e-9)
        return np.concatenate([to_world.T @ (self._position - ee), to_world.T @ normal]).astype(np.float32)


def aim_target_short(target: np.ndarray, margin: float) -> np.ndarray:
    """``target`` (target - EE and the facing normal, heading frame) moved ``margin`` (m) out
    along its normal, toward the vehicle: the point control is asked to hold."""
    normal = target[3:6] / max(float(np.linalg.norm(target[3:6])), 1e-9)
    moved = np.array(target, dtype=np.float32, copy=True)
    moved[:3] += margin * normal
    return moved
