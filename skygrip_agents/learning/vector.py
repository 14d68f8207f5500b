"""stable-baselines3 on a Gymnasium vector env: :class:`SB3VectorEnv` and :func:`make_training_env`.

stable-baselines3 steps its own ``VecEnv`` interface (``step_async`` / ``step_wait``, a list
of per-env info dicts, ``terminal_observation`` in the info of an env whose episode ended,
``TimeLimit.truncated`` for a truncation, the next episode's first observation in the
returned batch). :class:`SB3VectorEnv` gives it over any Gymnasium ``VectorEnv`` in
``SAME_STEP`` autoreset mode, the batched :class:`~skygrip_env.SkyGripVectorEnv` first of
all, so everything SB3 layers on a ``VecEnv`` works on it: ``VecNormalize``, ``VecMonitor``
(episode returns and lengths for the logs), ``EvalCallback``, checkpoints and ``--resume``,
``env_method`` (the start-spread curriculum's ``set_start_spread``, HER's
``compute_reward``), ``get_attr`` / ``set_attr``.

``seed(s)`` then ``reset()`` resets env ``i`` with seed ``s + i``, as SB3's ``make_vec_env``
seeds its envs; later episodes continue each env's generator.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

from skygrip_env import ConfigError, wrap_vector_observations

__all__ = ["SB3VectorEnv", "make_training_env"]


def _rows(infos: dict, n: int) -> list[dict]:
    """Gymnasium's vector infos (an array per key, ``_key`` masks) as one dict per env, the values
    as the single env gives them (numpy scalars as Python ones, vectors as rows)."""
    keys, columns, partial = [], [], []
    for key, value in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = infos.get(f"_{key}")
        if isinstance(value, dict):  # a nested info (the reset's "faults"): one dict per env
            column = _rows(value, n)
        else:
            column = value.tolist() if isinstance(value, np.ndarray) and value.ndim == 1 and value.dtype != object \
                else list(value)
        if mask is None or mask.all():
            keys.append(key)
            columns.append(column)
        else:
            partial.append((key, column, np.flatnonzero(mask).tolist()))
    out = [dict(zip(keys, row, strict=True)) for row in zip(*columns, strict=True)] if keys else [{} for _ in range(n)]
    for key, column, present in partial:
        for i in present:
            out[i][key] = column[i]
    return out


class SB3VectorEnv(VecEnv):
    """A stable-baselines3 ``VecEnv`` over a Gymnasium vector env in ``SAME_STEP`` autoreset mode.

    Args:
        env: the vector env (its ``metadata["autoreset_mode"]`` must be ``SAME_STEP``).
    """

    def __init__(self, env: gym.vector.VectorEnv) -> None:
        mode = env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ConfigError(f"SB3VectorEnv needs a vector env with autoreset_mode=SAME_STEP; this one has {mode!r}")
        self.env = env
        self.render_mode = getattr(env, "render_mode", None)
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None

    @property
    def _envs(self) -> list:
        """The single envs under the vector env (for ``get_attr`` / ``env_method``)."""
        return list(self.env.unwrapped.envs)

    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if self._options and all(o == self._options[0] for o in self._options) else None
        if options is not None and not options:
            options = None
        obs, infos = self.env.reset(seed=seeds, options=options)
        self.reset_infos = _rows(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.env.step(self._actions)
        dones = terminated | truncated
        rows = _rows(infos, self.num_envs)
        ended = np.flatnonzero(dones).tolist()
        if ended:  # Gymnasium batches the ended episodes' last obs and infos like the step's
            final_obs, final_rows = infos["final_obs"], _rows(infos["final_info"], self.num_envs)
            reset_rows = rows
            rows = list(rows)
            for i in ended:
                row = final_rows[i]
                row["terminal_observation"] = {k: v[i] for k, v in final_obs.items()} \
                    if isinstance(final_obs, dict) else final_obs[i]
                rows[i] = row
                self.reset_infos[i] = reset_rows[i]
        cut = (truncated & ~terminated).tolist()
        for i, row in enumerate(rows):  # as DummyVecEnv: every env, every step
            row["TimeLimit.truncated"] = cut[i]
        return obs, rewards.astype(np.float32), dones, rows

    def close(self) -> None:
        self.env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.env.render()) if self.render_mode == "rgb_array" else [None] * self.num_envs

    def _chosen(self, indices) -> list[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        envs = self._envs
        return [getattr(envs[i], attr_name) for i in self._chosen(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        envs = self._envs
        for i in self._chosen(indices):
            setattr(envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        envs = self._envs
        return [getattr(envs[i], method_name)(*method_args, **method_kwargs) for i in self._chosen(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices=None) -> list[bool]:
        return [False for _ in self._chosen(indices)]  # the single envs are unwrapped

    def _get_indices(self, indices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def make_training_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict | None = None, *,
                      obs_frame: str = "world", fine_features: bool = False, threads: int | str = "auto") -> VecEnv:
    """``n_envs`` batched envs of ``env_id`` (:class:`~skygrip_env.SkyGripVectorEnv`, physics on
    ``threads``), wrapped in the recipe's observation transforms, as an SB3 ``VecEnv`` with
    ``VecMonitor`` episode statistics; seeded ``seed + i`` at the first reset."""
    vector = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                          autoreset_mode=AutoresetMode.SAME_STEP, threads=threads, **dict(env_kwargs or {}))
    vector = wrap_vector_observations(vector, obs_frame, fine_features)
    env = VecMonitor(SB3VectorEnv(vector))
    env.seed(seed)
    return env
