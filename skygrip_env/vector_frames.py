"""The observation transforms of :mod:`skygrip_env.frames` for a whole batch of envs.

:class:`VectorHeadingFrame` and :class:`VectorFineFeatures` wrap a Gymnasium vector env
of a SkyGrip id (a :class:`~skygrip_env.SkyGripVectorEnv` or Gymnasium's sync / async
ones) as :class:`~skygrip_env.HeadingFrame` and :class:`~skygrip_env.FineFeatures` wrap a
single env, with the same values bit for bit: the heading frame is computed row by row in
compiled code with the scalar function's operations in its order (``atan2``, ``cos`` and
``sin`` from the C library, as :mod:`math` calls them); the fine features are
:func:`~skygrip_env.frames.fine_features` of the batch. An ended episode's
``info["final_obs"]`` (``autoreset_mode=SAME_STEP``) is transformed too, so a learner
bootstraps from the observation it would have seen. :func:`wrap_vector_observations` is
:func:`~skygrip_env.frames.wrap_observations` for vector envs (``make_vec`` refuses
``wrappers=`` for a ``vector_entry_point``: wrap the vector env instead).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper
from gymnasium.vector.utils import batch_space
from numba import njit

from skygrip_env.errors import ConfigError
from skygrip_env.frames import _STATE_KEY, FineFeatures, check_obs_frame, fine_features, heading_frame_obs
from skygrip_env.observation import state_layout

__all__ = ["VectorHeadingFrame", "VectorFineFeatures", "heading_frame_batch", "wrap_vector_observations"]


@njit(cache=True, nogil=True)
def _heading_rows(state, quat, rotated):  # pragma: no cover  (compiled)
    """In place, row by row: :func:`~skygrip_env.frames.to_heading_frame`'s arithmetic. ``quat``:
    the quaternion's first column; ``rotated``: the first column of each rotated (x, y) pair."""
    for i in range(state.shape[0]):
        w, x, y, z = state[i, quat], state[i, quat + 1], state[i, quat + 2], state[i, quat + 3]
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        c, s = math.cos(yaw), math.sin(yaw)
        ch, sh = math.cos(yaw / 2), math.sin(yaw / 2)
        q0, q1, q2, q3 = ch * w + sh * z, ch * x + sh * y, ch * y - sh * x, ch * z - sh * w
        if q0 < 0.0:
            q0, q1, q2, q3 = q0 * -1.0, q1 * -1.0, q2 * -1.0, q3 * -1.0
        state[i, quat], state[i, quat + 1], state[i, quat + 2], state[i, quat + 3] = q0, q1, q2, q3
        for k in range(rotated.shape[0]):
            j = rotated[k]
            a, b = state[i, j], state[i, j + 1]
            state[i, j], state[i, j + 1] = c * a + s * b, -s * a + c * b


def heading_frame_batch(states: np.ndarray, obs_mode: str) -> np.ndarray:
    """:func:`~skygrip_env.frames.to_heading_frame` of every row of ``states`` ((N, size)), float32."""
    layout = state_layout(obs_mode)
    state = np.array(states, dtype=np.float64)
    if state.ndim != 2 or state.shape[1] != layout.size:
        raise ConfigError(f"states of shape {state.shape} are not a batch of {obs_mode!r} state vectors "
                          f"(expected (N, {layout.size}))")
    rotated = [getattr(layout, name) for name in ("uav_vel", "target_rel", "target_normal")]
    columns = np.array([field.start for field in rotated if field is not None], dtype=np.int64)
    _heading_rows(state, layout.uav_quat.start, columns)
    return state.astype(np.float32)


def _obs_mode_of(env: VectorEnv) -> str:
    mode = getattr(env, "obs_mode", None)
    if mode is None:
        modes = env.get_attr("obs_mode") if hasattr(env, "get_attr") else ()
        mode = modes[0] if modes else None
    if mode not in _STATE_KEY:
        raise ConfigError(f"{type(env).__name__} is not a vector env of a SkyGrip id (no obs_mode)")
    return mode


class _FinalObs(VectorWrapper):
    """A vector observation wrapper that transforms ``info["final_obs"]`` as well (one object per
    ended env, or a dict of them for dict observations, as Gymnasium's vector infos hold it), so
    it works in every autoreset mode (Gymnasium's ``VectorObservationWrapper`` refuses
    ``SAME_STEP``, whose final observations it would leave untransformed)."""

    def observations(self, observations):  # pragma: no cover  (overridden)
        raise NotImplementedError

    def _one(self, observation):  # pragma: no cover  (overridden)
        raise NotImplementedError

    def _final(self, final, mask: np.ndarray):
        rows = np.flatnonzero(mask)
        if isinstance(final, dict):
            out = {key: value.copy() for key, value in final.items()}
            for i in rows:
                for key, value in self._one({k: v[i] for k, v in final.items()}).items():
                    out[key][i] = value
            return out
        out = final.copy()
        for i in rows:
            out[i] = self._one(final[i])
        return out

    def reset(self, *, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed, options=options)
        return self.observations(obs), infos

    def step(self, actions):
        obs, rewards, terminated, truncated, infos = self.env.step(actions)
        if "final_obs" in infos:
            infos = {**infos, "final_obs": self._final(infos["final_obs"], infos["_final_obs"])}
        return self.observations(obs), rewards, terminated, truncated, infos


class VectorHeadingFrame(_FinalObs):
    """:class:`~skygrip_env.HeadingFrame` for a vector env of a SkyGrip id (spaces unchanged)."""

    def __init__(self, env: VectorEnv) -> None:
        super().__init__(env)
        self.obs_mode = _obs_mode_of(env)
        self._key = _STATE_KEY[self.obs_mode]

    def observations(self, observations):
        if self._key is None:
            return heading_frame_batch(observations, self.obs_mode)
        return {**observations, self._key: heading_frame_batch(observations[self._key], self.obs_mode)}

    def _one(self, observation):
        return heading_frame_obs(observation, self.obs_mode)


class VectorFineFeatures(_FinalObs):
    """:class:`~skygrip_env.FineFeatures` for a vector env of a SkyGrip id with ``obs_mode="state"``."""

    def __init__(self, env: VectorEnv) -> None:
        super().__init__(env)
        obs_mode = _obs_mode_of(env)
        if obs_mode != "state":
            raise ConfigError(f"fine_features needs obs_mode='state' (the target is in the state vector); "
                              f"got obs_mode={obs_mode!r}")
        self.obs_mode = obs_mode
        single = FineFeatures.space_for(env.single_observation_space)
        self.single_observation_space = single
        self.observation_space = batch_space(single, env.num_envs)

    def observations(self, observations):
        return fine_features(observations)

    def _one(self, observation):
        return fine_features(observation)


def wrap_vector_observations(env: VectorEnv, obs_frame: str = "world", fine_features: bool = False) -> VectorEnv:
    """``env`` (a vector env of a SkyGrip id) in ``obs_frame``, then with ``fine_features``:
    :func:`~skygrip_env.frames.wrap_observations` for a batch."""
    if not isinstance(env, gym.vector.VectorEnv):
        raise ConfigError(f"wrap_vector_observations wraps a gymnasium VectorEnv; got {type(env).__name__}")
    if check_obs_frame(obs_frame) == "heading":
        env = VectorHeadingFrame(env)
    if fine_features:
        env = VectorFineFeatures(env)
    return env
