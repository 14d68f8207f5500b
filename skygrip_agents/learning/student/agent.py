"""A camera-only student distilled from the expert with DAgger, the expert as a privileged teacher.

The student sees what a deployed robot sees, the ``obs_mode="rgbd"`` observation:
the arm camera's RGB and metric depth and the state *without* the target. The
teacher is the state-observation expert; during training it reads the target
through :func:`skygrip_env.privileged_state` (the rgbd state plus ``info``'s target),
which the student never gets. DAgger (Ross et al., 2011): round 0 flies the
teacher, round ``r`` flies the student with probability ``1 - beta ** r``; the
teacher labels every step either way, the labels are aggregated and the student
refitted (warm-started from the last round).

The network (:func:`CNNPolicy`) has two parts. *Perception*: the image, averaged
down to 60 x 80, RGB and depth as four channels, through three convolutions; a
spatial softmax turns each of the 32 feature maps into a keypoint (expected x and
y), the depth there and how strongly it fired (Levine et al., 2016); with the
normalized heading-frame state they go through a 256-256 MLP to an estimate of the
target (target - EE and the facing normal, heading frame), regressed on the
privileged target. *Control*: a 256-256 MLP from the state and a target to the
tanh action, regressed on the teacher's labels with the privileged target (plus a
little noise) as its input. Running, control takes perception's estimate. Both are
fitted on the frames of every round, so perception learns the views the student's
own flight produces. (A first version with one head on shared features, trained
end to end on the actions, got worse as the student took over: on Align its
flown episodes went 30/30, 30/30, 25/30, 17/30, 13/30 successful over rounds 0-4,
with 0, 0, 5, 8, 11 contacts.)

With ``track`` (the default for new runs), perception also says whether the flower is
in view, trained on labels from projecting the privileged target into the image
(:func:`in_view`), and its target is regressed only on the frames where it is; running,
the student keeps a world-frame track of the target (:class:`StudentAgent`), so frames
without the flower hold the last estimate. Without it the student is stateless (one
frame, plus the previous action that the state carries); older runs load as that.

With ``controller`` (``train.py --controller pretrained:dagger``), control is a state
policy trained on the privileged state (BC or DAgger, :mod:`skygrip_agents.imitation`),
fed perception's estimate in the target's place, and only perception is trained: the
student's own control MLP, fitted on the aggregate, held the flower looser than the state
policies do (Align development seeds: 24/30 from the privileged target, median 2.37 cm).

Runs: ``train.py --algo student --env SkyGrip-Align-v0`` writes
``runs/student/<env>_<n>/policy.pt`` (``evaluate.py --agent torch:PATH``,
``--agent pretrained:student``).
"""

from __future__ import annotations

import functools
import math
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_agents.imitation import MLPPolicy, _torch, _write_run, hold_margin_of, load_policy
from skygrip_agents.perception.localization import project
from skygrip_env import (
    FINE_FEATURES,
    ConfigError,
    privileged_state,
    quat_to_mat,
    state_layout,
    to_heading_frame,
    yaw_of_quat,
)
from skygrip_env import robot_spec as spec

__all__ = ["IMAGE_SIZE", "CNNPolicy", "StudentAgent", "plate_clearance", "preprocess", "train_student"]

#: (height, width) the student's network sees; larger camera images are averaged down to it.
IMAGE_SIZE = (60, 80)
#: m, depth divided by this before the network (0 stays "no return").
DEPTH_SCALE = 2.0
_STATE = state_layout("rgbd")
_AUX = slice(state_layout("state").target_rel.start, state_layout("state").target_normal.stop)
_FINE = dict(FINE_FEATURES)  # field -> scale of the squashed copies (m, m/s)
#: the steady gain of the student's world-frame track (StudentAgent).
TRACK_GAIN = 0.2
#: px, how far inside the image the pollination point must be to count as in view (training labels).
VIEW_MARGIN = 4
#: rad/s, the yaw rate of the look-around before the first sighting (StudentAgent with ``scan``).
SCAN_YAW_RATE = 0.8
#: m, the plate's front face ahead of the arm camera, along its optical axis (robot_spec).
PLATE_DEPTH = float(spec.EE_OFFSET[0] - spec.CAMERA_OFFSET[0])
#: agent steps (0.5 s at the envs' default 50 Hz) and m/s: the clearance reflex's level climb
#: (StudentAgent with ``clearance_reflex``), restarted by every frame that sees something near.
REFLEX_STEPS, REFLEX_CLIMB_RATE = 25, 1.0
#: s, the clearance reflex also fires when the plate would reach what it sees within this time
#: at the rate the clearance is closing (StudentAgent with ``clearance_reflex``).
REFLEX_TIME_TO_CONTACT = 0.15
#: m, the largest ``clearance_reflex`` a student may carry.
MAX_CLEARANCE_REFLEX = 0.1
#: m, the track check (StudentAgent with ``track_check``) brakes when depth sees something
#: within TRACK_CHECK_NEAR of the plate while the track puts the target TRACK_CHECK_GAP farther
#: than that; when the track's target is in view within TRACK_CHECK_RANGE of the camera and
#: the depth there (the nearest return of a 7 x 7 patch) lies TRACK_CHECK_BEYOND behind it;
#: or when the track's target is within TRACK_CHECK_UNSEEN of the end-effector but out of view.
TRACK_CHECK_NEAR, TRACK_CHECK_GAP, TRACK_CHECK_RANGE, TRACK_CHECK_BEYOND = 0.3, 0.25, 0.5, 0.25
TRACK_CHECK_UNSEEN = 0.2
#: agent steps (0.5 s at 50 Hz), 1/s and m/s^2: the track check's level brake, restarted by
#: every frame that fails the check (:func:`brake_action`).
BRAKE_STEPS, _BRAKE_GAIN, _BRAKE_MAX_ACCEL = 25, 4.0, 3.0
_REFLEX_CLIMB_GAIN, _REFLEX_MAX_CLIMB_ACCEL = 10.0, 10.0  # 1/s, m/s^2
_SCAN_LEVEL_GAIN = 8.0  # 1/s, body rate per radian between body z and the wanted thrust axis
_SCAN_DRIFT_GAIN = 1.5  # 1/s, horizontal acceleration per m/s of drift
_SCAN_CLIMB_GAIN = 2.0  # 1/s, vertical acceleration per m/s of climb or sink
_DEFAULTS = dict(steps_per_round=600, batch_size=128, control_steps_per_round=3000, control_batch_size=512,
                 learning_rate=1e-3, weight_decay=1e-5, target_noise=[0.005, 0.02], near_weight=0.0)


def preprocess(obs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rgb uint8 (3, 60, 80), depth float16 (1, 60, 80), heading-frame state float32 (26,)) from an
    rgbd observation of any image size that is a whole multiple of 60 x 80 (160 x 120 by default).

    RGB is averaged over each block; depth over the block's valid pixels (0 where none is).
    """
    if not isinstance(obs, dict) or not {"rgb", "depth", "state"} <= set(obs):
        raise ConfigError("the camera-only student reads rgbd observations (obs_mode='rgbd'): "
                          "a dict with 'rgb', 'depth' and 'state'")
    rgb, depth = np.asarray(obs["rgb"]), np.asarray(obs["depth"], dtype=np.float32)
    h, w = IMAGE_SIZE
    if rgb.ndim != 3 or rgb.shape[0] % h or rgb.shape[1] % w or rgb.shape[0] // h != rgb.shape[1] // w:
        raise ConfigError(f"image of {rgb.shape[1]}x{rgb.shape[0]}: the student needs a whole multiple "
                          f"of {w}x{h} (image_size=(160, 120) by default)")
    k = rgb.shape[0] // h
    sums = np.zeros((h, w, 3), np.uint32)  # the blocks' sums: exact, and faster than a float mean
    for i in range(k):
        for j in range(k):
            sums += rgb[i::k, j::k]
    blocks = sums / np.float32(k * k)
    d = depth.reshape(h, k, w, k)
    valid = (d > 0).sum(axis=(1, 3))
    mean_depth = np.where(valid > 0, d.sum(axis=(1, 3)) / np.maximum(valid, 1), 0.0)
    state = to_heading_frame(np.asarray(obs["state"], dtype=np.float32), "rgbd")
    return (np.rint(blocks).astype(np.uint8).transpose(2, 0, 1),
            (mean_depth / DEPTH_SCALE).astype(np.float16)[None], state)


def _aux_target(privileged: np.ndarray) -> np.ndarray:
    """The auxiliary head's target: target - EE and the facing normal, heading frame (6,)."""
    return to_heading_frame(privileged, "state")[_AUX]


def _check_controller(controller: dict) -> None:
    """A state policy the student can use as its control: heading frame, state observations."""
    if controller.get("policy") == "cnn" or controller.get("obs_mode", "state") != "state":
        raise ConfigError("the student's controller must be a state policy (train.py --algo bc or dagger), "
                          f"got one of obs_mode={controller.get('obs_mode')!r}, "
                          f"policy={controller.get('policy')!r}")
    if controller.get("obs_frame") != "heading":
        raise ConfigError(f"the student's controller must read the heading frame (obs_frame='heading'), got "
                          f"obs_frame={controller.get('obs_frame')!r}")


def CNNPolicy(state_dim: int = _STATE.size, act_dim: int = 6, aux_dim: int = 6, channels: int = 32,  # noqa: N802
              hidden=(256, 256), visibility: bool = False, controller: dict | None = None):
    """The student network (module docstring): ``forward(rgb, depth, state) -> (action, target)``.

    ``perceive(rgb, depth, state)`` is the CNN's estimate of the target (target - EE and the
    facing normal, heading frame); ``control(state, target)`` the MLP from the state and that
    estimate to the action. Training feeds ``control`` the privileged target (the teacher's,
    with a little noise); running, the student feeds it its own estimate. With
    ``visibility``, perception also says whether the flower is in view:
    ``perceive_seen(rgb, depth, state) -> (target, logit)``.

    ``controller`` (the settings of a heading-frame BC or DAgger policy,
    :func:`~skygrip_agents.imitation.MLPPolicy`): control is that state policy, reading the
    state with the estimate in the target's place, instead of an MLP of the student's own
    (``state_controller``; its weights are loaded into it, and training leaves them as they are).
    """
    torch = _torch()
    nn = torch.nn
    full = state_layout("state")
    fine_fields = [(getattr(full, name), scale) for name, scale in FINE_FEATURES]

    def mlp(width, out):
        layers = []
        for size in hidden:
            layers += [nn.Linear(width, size), nn.ReLU()]
            width = size
        return nn.Sequential(*layers, nn.Linear(width, out))

    class _Student(nn.Module):
        def __init__(self):
            super().__init__()
            c = channels
            self.conv = nn.Sequential(
                nn.Conv2d(4, c // 2, 5, stride=2, padding=2), nn.ReLU(),
                nn.Conv2d(c // 2, c, 3, stride=2, padding=1), nn.ReLU(),
                nn.Conv2d(c, c, 3, stride=1, padding=1))
            self.softmax_temperature = nn.Parameter(torch.ones(1))
            self.visibility = bool(visibility)
            self.perception = mlp(4 * c + state_dim, aux_dim + int(self.visibility))
            if controller is None:
                self.controller, self.state_controller = mlp(state_dim + aux_dim + 6, act_dim), None
            else:
                _check_controller(controller)
                self.controller = None
                self.state_controller = MLPPolicy(int(controller["obs_dim"]), act_dim,
                                                  tuple(controller["hidden"]))
                self.state_controller.requires_grad_(False)
                self.controller_fine = bool(controller.get("fine_features", False))
            self.register_buffer("state_mean", torch.zeros(state_dim))
            self.register_buffer("state_std", torch.ones(state_dim))
            self.register_buffer("aux_mean", torch.zeros(aux_dim))
            self.register_buffer("aux_std", torch.ones(aux_dim))

        def features(self, rgb, depth):
            depth = depth.float()
            x = torch.cat([rgb.float() / 255.0, depth], dim=1)
            logits = self.conv(x)  # (B, C, h, w)
            b, c, h, w = logits.shape
            flat = logits.reshape(b, c, h * w)
            attention = torch.softmax(flat / self.softmax_temperature, dim=-1)
            ys = torch.linspace(-1.0, 1.0, h, device=x.device)
            xs = torch.linspace(-1.0, 1.0, w, device=x.device)
            grid_y, grid_x = torch.meshgrid(ys, xs, indexing="ij")
            kx = attention @ grid_x.reshape(-1, 1)
            ky = attention @ grid_y.reshape(-1, 1)
            small_depth = nn.functional.adaptive_avg_pool2d(depth, (h, w)).reshape(b, 1, h * w)
            kd = (attention * small_depth).sum(-1, keepdim=True)
            strength = flat.amax(-1, keepdim=True)
            return torch.cat([kx, ky, kd, strength], dim=-1).reshape(b, 4 * c)

        def _state(self, state):
            return (state - self.state_mean) / self.state_std

        def perceive_seen(self, rgb, depth, state):
            z = torch.cat([self.features(rgb, depth), self._state(state)], dim=-1)
            out = self.perception(z)
            target = out[:, :aux_dim] * self.aux_std + self.aux_mean
            return target, (out[:, aux_dim] if self.visibility else None)

        def perceive(self, rgb, depth, state):
            return self.perceive_seen(rgb, depth, state)[0]

        def control(self, state, target):
            x = torch.cat([state, target], dim=-1)  # the heading-frame state layout
            # The last centimetres and cm/s stay visible next to the metre-scale normalization
            # (skygrip_env.fine_features, in torch).
            fine = torch.cat([torch.tanh(x[:, f] / scale) for f, scale in fine_fields], dim=-1)
            if self.state_controller is not None:  # the state policy, the estimate as its target
                return self.state_controller(torch.cat([x, fine], dim=-1) if self.controller_fine else x)
            z = torch.cat([self._state(state), (target - self.aux_mean) / self.aux_std, fine], dim=-1)
            return torch.tanh(self.controller(z))

        def forward(self, rgb, depth, state):
            target = self.perceive(rgb, depth, state)
            return self.control(state, target), target

    return _Student()


class StudentAgent:
    """A trained student (``policy.pt`` with ``policy: cnn``) as an evaluate.py agent, rgbd observations.

    A student trained with ``track`` (its perception also says whether the flower is in
    view) keeps the target in the world frame: each frame that sees the flower moves the
    track toward the frame's estimate (taken to the world with the state's end-effector
    position and heading) by ``max(track_gain, 1 / k)`` at the ``k``-th sighting, a running
    mean that settles to an exponential one; frames that do not see it leave the track as
    it was, and control reads the track. Without a sighting yet, control reads the frame's
    own estimate. (The flower does not move; the vehicle's own pose is in the state.)

    Two settings of the policy file change what it does, not its weights: ``hold_margin`` (m)
    feeds control the target moved that far out along its normal (:func:`aim_short`), and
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

    def __init__(self, path: Path | str | None = None, *, policy=None, settings: dict | None = None) -> None:
        torch = _torch()
        if policy is None:
            policy, settings = load_policy(Path(path))
            torch.set_num_threads(1)
        self.policy, self.settings = policy.eval(), dict(settings or {})
        self.track = bool(getattr(self.policy, "visibility", False))
        self.track_gain = float(self.settings.get("track_gain", TRACK_GAIN))
        self.scan = self.track and bool(self.settings.get("scan", False))
        self.hold_margin = hold_margin_of(self.settings)
        self.clearance_reflex = float(self.settings.get("clearance_reflex", 0.0))
        if not 0.0 <= self.clearance_reflex <= MAX_CLEARANCE_REFLEX:
            raise ConfigError(f"clearance_reflex={self.clearance_reflex} must be within "
                              f"[0, {MAX_CLEARANCE_REFLEX}] m")
        self.track_check = self.settings.get("track_check", False)
        if not isinstance(self.track_check, bool):
            raise ConfigError(f"track_check={self.track_check!r} must be true or false")
        if self.track_check and not self.track:
            raise ConfigError("track_check=True needs a student that keeps a track (trained with track=True)")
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
                target = t.as_tensor(aim_short(target[0].numpy(), self.hold_margin))[None]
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

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """stable-baselines3-compatible: (action, state)."""
        return self.act(observation), state


def aim_short(target: np.ndarray, margin: float) -> np.ndarray:
    """``target`` (target - EE and the facing normal, heading frame) moved ``margin`` (m) out
    along its normal, toward the vehicle: the point control is asked to hold."""
    normal = target[3:6] / max(float(np.linalg.norm(target[3:6])), 1e-9)
    moved = np.array(target, dtype=np.float32, copy=True)
    moved[:3] += margin * normal
    return moved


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


def in_view(obs, privileged: np.ndarray, standoff: float, margin: float = VIEW_MARGIN) -> bool:
    """Whether the flower's pollination point (``standoff`` m behind the privileged target) is in
    the rgbd observation's image, at least ``margin`` px inside it and in front of the camera:
    the label of the student's visibility output."""
    layout = state_layout("state")
    privileged = np.asarray(privileged, dtype=float)
    target = privileged[layout.ee_pos] + privileged[layout.target_rel]
    point = target - standoff * privileged[layout.target_normal]
    height, width = np.shape(obs["rgb"])[:2]
    u, v, depth = project(point, np.asarray(obs["state"], float), spec.camera_intrinsics(width, height))
    return bool(depth > 0.02 and margin <= u <= width - margin and margin <= v <= height - margin)


class _Buffer:
    """The aggregated DAgger data: preprocessed frames, states, teacher labels, auxiliary targets
    and whether the flower was in view."""

    def __init__(self) -> None:
        self.rgb, self.depth, self.state, self.label, self.aux, self.seen = [], [], [], [], [], []

    def add(self, obs, privileged: np.ndarray, label: np.ndarray, seen: bool = True) -> None:
        rgb, depth, state = preprocess(obs)
        self.rgb.append(rgb)
        self.depth.append(depth)
        self.state.append(state)
        self.label.append(np.asarray(label, dtype=np.float32))
        self.aux.append(_aux_target(privileged))
        self.seen.append(bool(seen))

    def __len__(self) -> int:
        return len(self.label)

    def arrays(self):
        return (np.stack(self.rgb), np.stack(self.depth), np.stack(self.state), np.stack(self.label),
                np.stack(self.aux), np.asarray(self.seen, dtype=np.float32))


def _fit(policy, data: _Buffer, *, seed: int, steps_per_round: int, batch_size: int,
         control_steps_per_round: int, control_batch_size: int, learning_rate: float, weight_decay: float,
         target_noise=(0.005, 0.02), near_weight=0.0, optimizers=None):
    """One round's fitting on the aggregate: ``steps_per_round`` Adam steps of the perception (CNN ->
    target, on minibatches of frames) and ``control_steps_per_round`` of the controller (state +
    privileged target with N(0, target_noise) noise (m on target - EE, unit on the normal) ->
    the teacher's action). ``near_weight`` adds that weight times the squared error of
    ``tanh(target_rel / 0.1 m)`` (the fine feature control reads) to perception's loss, which
    keeps the last centimetres large where the target's spread is metres (Approach). Returns
    (optimizers, action loss, target loss, in-view loss), the
    losses the means of the last tenth of each, the target loss in units of the target's spread
    (with the near term when ``near_weight``; on the in-view frames when the policy has the
    in-view output; its loss 0 when it has not)."""
    torch = _torch()
    torch.manual_seed(seed)
    rgb, depth, state, label, aux, seen = (torch.as_tensor(a) for a in data.arrays())
    if optimizers is None:
        perception = [p for n, p in policy.named_parameters()
                      if not n.startswith(("controller.", "state_controller."))]
        adam = dict(lr=learning_rate, weight_decay=weight_decay)
        own = policy.controller  # None when a fixed state controller steers
        optimizers = (torch.optim.Adam(perception, **adam),
                      None if own is None else torch.optim.Adam(own.parameters(), **adam))
    seeing, steering = optimizers
    generator = torch.Generator().manual_seed(seed)
    policy.train()
    n = len(label)
    aux_losses, seen_losses, action_losses = [], [], []
    for step in range(steps_per_round):
        idx = torch.randint(n, (min(batch_size, n),), generator=generator)
        predicted, logit = policy.perceive_seen(rgb[idx], depth[idx], state[idx])
        error = torch.mean(((predicted - aux[idx]) / policy.aux_std) ** 2, dim=-1)
        if near_weight:
            scale = _FINE["target_rel"]
            near = torch.tanh(predicted[:, :3] / scale) - torch.tanh(aux[idx][:, :3] / scale)
            error = error + near_weight * torch.mean(near ** 2, dim=-1)
        if logit is None:
            target_loss = torch.mean(error)
            seen_loss = torch.zeros(())
        else:  # the target where the flower is in view (elsewhere no frame can tell), and whether it is
            mask = seen[idx]
            target_loss = torch.sum(error * mask) / mask.sum().clamp_min(1.0)
            seen_loss = torch.nn.functional.binary_cross_entropy_with_logits(logit, mask)
        loss = target_loss + seen_loss
        seeing.zero_grad()
        loss.backward()
        seeing.step()
        if step >= steps_per_round - max(1, steps_per_round // 10):
            aux_losses.append(float(target_loss.detach()))
            seen_losses.append(float(seen_loss.detach()))
    noise = torch.tensor([target_noise[0]] * 3 + [target_noise[1]] * 3, dtype=torch.float32)
    if steering is None:  # a fixed state controller: its loss on the aggregate, privileged target
        with torch.no_grad():
            idx = torch.randint(n, (min(4 * control_batch_size, n),), generator=generator)
            action_losses.append(float(torch.mean((policy.control(state[idx], aux[idx]) - label[idx]) ** 2)))
        control_steps_per_round = 0
    for step in range(control_steps_per_round):
        idx = torch.randint(n, (min(control_batch_size, n),), generator=generator)
        target = aux[idx] + noise * torch.randn(len(idx), 6, generator=generator)
        loss = torch.mean((policy.control(state[idx], target) - label[idx]) ** 2)
        steering.zero_grad()
        loss.backward()
        steering.step()
        if step >= control_steps_per_round - max(1, control_steps_per_round // 10):
            action_losses.append(float(loss.detach()))
    policy.eval()
    return (optimizers, float(np.mean(action_losses or [np.nan])), float(np.mean(aux_losses or [np.nan])),
            float(np.mean(seen_losses or [np.nan])))


def _rollouts(env: gym.Env, teacher, student: StudentAgent | None, beta: float, episodes: int, seed: int,
              rng: np.random.Generator, data: _Buffer) -> tuple[int, int]:
    """Fly ``episodes`` episodes (the teacher, or the student with probability ``1 - beta``), the teacher
    labelling every step from the privileged state; returns (successes, flower contacts). The
    student sees every frame (its track follows them all) whoever flies the step."""
    successes = contacts = 0
    standoff = env.unwrapped.standoff
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        teacher.reset(seed + i)
        if student is not None:
            student.reset(seed + i)
        done = False
        while not done:
            privileged = privileged_state(obs, info)
            label = teacher.act(privileged)
            data.add(obs, privileged, label, in_view(obs, privileged, standoff))
            proposal = None if student is None else student.act(obs)
            action = label if proposal is None or rng.random() < beta else proposal
            teacher.applied(action)  # its observer follows what was flown
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
        contacts += info["termination_reason"] == "flower_contact"
    return successes, contacts


def train_student(env_id: str, *, rounds: int = 8, episodes_per_round: int = 30, beta: float = 0.5,
                  seed: int = 0, env_kwargs: dict | None = None, out: Path = Path("runs"),
                  record: dict | None = None, progress: bool = False, track: bool = True,
                  controller: Path | str | None = None, scan: bool = False, **fit_kwargs) -> Path:
    """DAgger of the camera-only student with the state expert as the privileged teacher; returns the
    run folder ``<out>/student/<env>_<n>/``. Round ``r`` uses seeds ``seed + 1000 r + i``.

    ``track``: perception also learns whether the flower is in view (labelled by projecting
    the privileged target into the image, :func:`in_view`), its target only where it is, and
    the student keeps a world-frame track of it (:class:`StudentAgent`); ``False`` is the
    first, stateless design.

    ``controller``: the ``policy.pt`` of a BC or DAgger policy of ``env_id`` (heading frame)
    that becomes the student's control, fed the state and perception's estimate; only
    perception is trained then (on the frames of the student's own flights with that
    control), and the run's ``policy.pt`` carries the controller's weights.

    ``scan`` (with ``track``): until it first sees the flower the student looks around
    (:func:`scan_action`, hand-written) instead of flying on the estimate of a frame without it;
    its own flights in training do the same."""
    from skygrip_agents import ExpertAgent
    from skygrip_agents.settings import settings_for_env
    from skygrip_agents.training import REPORT_SEEDS, next_run_dir

    env_kwargs = dict(env_kwargs or {})
    if env_kwargs.setdefault("obs_mode", "rgbd") != "rgbd":
        raise ConfigError(f"the student trains on obs_mode='rgbd', got obs_mode={env_kwargs['obs_mode']!r}")
    if rounds < 1 or episodes_per_round < 1:
        raise ConfigError(f"rounds={rounds} and episodes_per_round={episodes_per_round} must be >= 1")
    if seed + 1000 * rounds + episodes_per_round >= REPORT_SEEDS:
        raise ConfigError(f"seed={seed}: the student's episodes would reach the report seeds "
                          f"({REPORT_SEEDS} up)")
    if not 0.0 <= beta <= 1.0:
        raise ConfigError(f"beta={beta} must be in [0, 1]")
    if scan and not track:
        raise ConfigError("scan=True needs track=True (the look-around ends at the track's first sighting)")
    if not 0.0 <= float(fit_kwargs.get("near_weight", 0.0)) <= 1e3:
        raise ConfigError(f"near_weight={fit_kwargs['near_weight']} must be in [0, 1000]")
    unknown = set(fit_kwargs) - set(_DEFAULTS)
    if unknown:
        raise ConfigError(f"train_student: unknown option(s) {sorted(unknown)}; allowed: {sorted(_DEFAULTS)}")
    options = {**_DEFAULTS, **fit_kwargs}
    torch = _torch()
    threads = torch.get_num_threads()
    # One thread: on a shared 2-core machine two torch threads beside the renderer spin-wait
    # for each other (measured: 87-120 ms per student step against 7 ms on one thread).
    torch.set_num_threads(1)
    env = gym.make(env_id, **env_kwargs)
    u = env.unwrapped
    if u.obs_mode != "rgbd":
        raise ConfigError(f"{env_id} has no rgbd observations")
    teacher = ExpertAgent(settings_for_env(env_id, standoff=u.standoff), "state", "rates", u.control_dt)
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    control_settings = None
    if controller is not None:
        state_policy, control_settings = load_policy(Path(controller))
        _check_controller(control_settings)
        if control_settings.get("env") != env_id:
            raise ConfigError(f"controller {controller} was trained on {control_settings.get('env')}, "
                              f"not {env_id}")
        control_settings = {k: v for k, v in control_settings.items() if k != "round_log"}
        control_settings["source"] = str(controller)
    policy = CNNPolicy(visibility=track, controller=control_settings)
    if controller is not None:
        policy.state_controller.load_state_dict(state_policy.state_dict())
    data, log, optimizers, student = _Buffer(), [], None, None
    start = time.perf_counter()
    for r in range(rounds):
        share = 1.0 if student is None else beta ** r
        flown = time.perf_counter()
        successes, contacts = _rollouts(env, teacher, student, share, episodes_per_round, seed + 1000 * r,
                                        rng, data)
        flown = time.perf_counter() - flown
        if r == 0:  # the normalization comes from the teacher's own episodes
            _, _, states, _, aux, _ = data.arrays()
            policy.state_mean.copy_(torch.as_tensor(states.mean(0)))
            policy.state_std.copy_(torch.as_tensor(states.std(0)).clamp_min(1e-3))
            policy.aux_mean.copy_(torch.as_tensor(aux.mean(0)))
            policy.aux_std.copy_(torch.as_tensor(aux.std(0)).clamp_min(1e-2))
        fitted = time.perf_counter()
        optimizers, action_loss, aux_loss, seen_loss = _fit(policy, data, seed=seed + r,
                                                            optimizers=optimizers, **options)
        fitted = time.perf_counter() - fitted
        student = StudentAgent(policy=policy, settings={"track_gain": TRACK_GAIN, "scan": bool(scan)})
        log.append({"round": r, "samples": len(data), "episodes": episodes_per_round, "expert_share": share,
                    "success_flown": successes / episodes_per_round,
                    "contacts_flown": contacts / episodes_per_round, "action_loss": action_loss,
                    "aux_loss": aux_loss, "seen_loss": seen_loss, "in_view": float(np.mean(data.seen)),
                    "fly_seconds": round(flown, 1), "fit_seconds": round(fitted, 1)})
        if progress:
            print(f"student {env_id} round {r}: {len(data)} samples, flown {successes}/{episodes_per_round} "
                  f"success, {contacts} contacts (expert share {share:.3f}), action loss {action_loss:.4f}, "
                  f"aux loss {aux_loss:.3f}, in-view loss {seen_loss:.3f} ({flown:.0f} s flying, "
                  f"{fitted:.0f} s fitting)", flush=True)
    env.close()
    torch.set_num_threads(threads)
    wall = time.perf_counter() - start
    settings: dict[str, Any] = {
        "algo": "student", "policy": "cnn", "env": env_id, "obs_mode": "rgbd", "obs_frame": "heading",
        "image_size": list(IMAGE_SIZE), "obs_dim": _STATE.size, "act_dim": 6, "rounds": rounds,
        "episodes_per_round": episodes_per_round, "beta": beta, "seed": seed, "env_kwargs": env_kwargs,
        "track": bool(track), "track_gain": TRACK_GAIN, "scan": bool(scan) and bool(track), "round_log": log,
        **options}
    if control_settings is not None:
        settings["controller"] = control_settings
    record = record or dict(algo="student", env=env_id, seed=seed, rounds=rounds,
                            episodes_per_round=episodes_per_round, beta=beta)
    return _write_run(next_run_dir(Path(out), "student", env_id), policy, settings, record, wall, len(data))
