"""Heading-frame observations: the state vector with the vehicle's yaw taken out.

The env's state vector is in the world frame (see :mod:`skygrip_env.observation`).
A flower may face any direction, so a policy that reads world-frame vectors must
learn the same manoeuvre once per heading. :func:`to_heading_frame` expresses the
direction-carrying fields in the *heading frame* instead: z up, x along the
vehicle's heading (its yaw about world z), so the same situation reads the same
whatever way the flower faces::

    field           world frame (env)          heading frame
    uav_quat        attitude                   attitude relative to the heading (tilt only, yaw 0, w >= 0)
    uav_vel         world, m/s                 heading axes, m/s
    target_rel      world, m                   heading axes, m
    target_normal   world, unit                heading axes, unit
    others          unchanged (positions in the room, body rates, arm, previous action)

The layout, sizes and bounds are the env's; only the values change. The env is
untouched: :class:`HeadingFrame` is an ``ObservationWrapper`` for training, and a
policy trained on it applies the same function at evaluation time
(``SB3Agent`` reads ``obs_frame: heading`` from the run's ``config.yml``), so it is
scored on the unchanged env.

*Fine features* (:data:`FINE_FEATURES`, :class:`FineFeatures`) append squashed copies
of the fields that decide the last centimetres, ``tanh(target_rel / 0.1 m)`` and
``tanh(uav_vel / 0.2 m/s)``, to a state vector. On Approach the target starts 1-4 m
away, so a running normalization's scale is metres and a 1 cm error is a few
hundredths of a standard deviation; the squashed copies keep it near 0.1 (their slope
is 1 / scale at zero). Imitation (``--fine-features``) and the RL recipes
(``fine_features: true`` in a training recipe) use the same ones.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from skygrip_env.errors import ConfigError
from skygrip_env.observation import state_layout

__all__ = ["OBS_FRAMES", "HeadingFrame", "to_heading_frame", "heading_frame_obs", "check_obs_frame",
           "FINE_FEATURES", "FineFeatures", "fine_features", "wrap_observations"]

OBS_FRAMES = ("world", "heading")
_STATE_KEY = {"state": None, "goal": "observation", "rgbd": "state"}  # where the state vector lives

#: (field, scale) of the fine features: tanh(field / scale), appended in this order.
FINE_FEATURES = (("target_rel", 0.1), ("uav_vel", 0.2))


def check_obs_frame(obs_frame: str) -> str:
    """``obs_frame`` if it is one of :data:`OBS_FRAMES`, else :class:`ConfigError`."""
    if obs_frame not in OBS_FRAMES:
        raise ConfigError(f"obs_frame={obs_frame!r} is not allowed; choose one of {list(OBS_FRAMES)}")
    return obs_frame


def _rotate(vec: np.ndarray, c: float, s: float) -> None:
    """In place: ``vec`` (world) into the heading frame, R_z(-yaw) with c, s = cos, sin(yaw)."""
    x, y = vec[0], vec[1]
    vec[0], vec[1] = c * x + s * y, -s * x + c * y


def to_heading_frame(state: np.ndarray, obs_mode: str) -> np.ndarray:
    """A copy of the state vector ``state`` of ``obs_mode`` in the heading frame (table above).

    ``state`` is one vector (the env's float32 layout); the result has its dtype.
    """
    layout = state_layout(obs_mode)
    state = np.array(state, dtype=np.float64)
    if state.shape != (layout.size,):
        raise ConfigError(f"state of shape {state.shape} is not a {obs_mode!r} state vector "
                          f"(expected ({layout.size},))")
    q = state[layout.uav_quat]  # a view
    w, x, y, z = q
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    c, s = math.cos(yaw), math.sin(yaw)
    ch, sh = math.cos(yaw / 2), math.sin(yaw / 2)
    # (ch, 0, 0, -sh) (x) q: the attitude with its yaw removed.
    q[:] = (ch * w + sh * z, ch * x + sh * y, ch * y - sh * x, ch * z - sh * w)
    if q[0] < 0.0:  # q and -q are one attitude: the tilt-only quaternion with w >= 0
        q *= -1.0
    for name in ("uav_vel", "target_rel", "target_normal"):
        field = getattr(layout, name)
        if field is not None:
            _rotate(state[field], c, s)  # a view: rotates the state's own entries
    return state.astype(np.float32)


def heading_frame_obs(obs, obs_mode: str):
    """The observation ``obs`` (array or dict, as the env returns it) with its state in the heading frame."""
    key = _STATE_KEY[obs_mode]
    if key is None:
        return to_heading_frame(obs, obs_mode)
    return {**obs, key: to_heading_frame(obs[key], obs_mode)}


class HeadingFrame(gym.ObservationWrapper):
    """Observations of a SkyGrip env in the heading frame (see the module docstring).

    The observation space is unchanged (same layout and bounds); rewards, ``info``
    and the success metric are the env's.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        obs_mode = getattr(env.unwrapped, "obs_mode", None)
        if obs_mode not in _STATE_KEY:
            raise ConfigError(f"HeadingFrame wraps SkyGrip envs; {env!r} has no SkyGrip obs_mode")
        self.obs_mode = obs_mode

    def observation(self, observation):
        return heading_frame_obs(observation, self.obs_mode)


def fine_features(states: np.ndarray) -> np.ndarray:
    """``states`` (one ``obs_mode="state"`` vector or a batch of them) with the fine features
    of :data:`FINE_FEATURES` appended (float32; 6 more entries per vector)."""
    states = np.asarray(states, dtype=np.float32)
    layout = state_layout("state")
    if states.shape[-1:] != (layout.size,):
        raise ConfigError(f"fine features need state vectors of size {layout.size}; got shape {states.shape}")
    extra = [np.tanh(states[..., getattr(layout, name)] / scale) for name, scale in FINE_FEATURES]
    return np.concatenate([states, *extra], axis=-1).astype(np.float32)


class FineFeatures(gym.ObservationWrapper):
    """A SkyGrip env with ``obs_mode="state"`` whose observations carry the fine features
    (:func:`fine_features`) after the state vector; wrap it after :class:`HeadingFrame`
    to take them in the heading frame. Rewards, ``info`` and the metric are the env's.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        obs_mode = getattr(env.unwrapped, "obs_mode", None)
        if obs_mode != "state":
            raise ConfigError(f"fine_features needs obs_mode='state' (the target is in the state vector); "
                              f"got obs_mode={obs_mode!r}")
        self.observation_space = self.space_for(env.observation_space)

    @staticmethod
    def space_for(space: gym.spaces.Box) -> gym.spaces.Box:
        """The observation space of a state space ``space`` with the fine features appended."""
        n = fine_features(space.low).size - space.shape[0]  # the appended entries, each in [-1, 1]
        return gym.spaces.Box(low=np.concatenate([space.low, -np.ones(n, np.float32)]),
                              high=np.concatenate([space.high, np.ones(n, np.float32)]), dtype=np.float32)

    def observation(self, observation):
        return fine_features(observation)


def wrap_observations(env: gym.Env, obs_frame: str = "world", fine_features: bool = False) -> gym.Env:
    """``env`` with the observation transforms of a learned policy's recipe: in ``obs_frame``
    (:class:`HeadingFrame` for ``"heading"``), then with ``fine_features``
    (:class:`FineFeatures`). The ``wrapper_class`` of stable-baselines3's ``make_vec_env``."""
    if check_obs_frame(obs_frame) == "heading":
        env = HeadingFrame(env)
    if fine_features:
        env = FineFeatures(env)
    return env
