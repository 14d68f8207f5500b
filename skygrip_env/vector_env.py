"""SkyGripVectorEnv: N envs of one SkyGrip id stepped in one process, the physics batched.

``gym.make_vec("SkyGrip-Approach-v0", num_envs=64)`` returns it (every id registers it as
its ``vector_entry_point``; ``vectorization_mode="sync"`` / ``"async"`` still give
Gymnasium's own). Each env keeps its own ``MjModel`` / ``MjData`` (a reset resizes the
flowers through model fields) and its own random generator, drawn in the single env's
order, so env ``i`` reset with seed ``s + i`` plays exactly the episode of
``gym.make(id)`` reset with that seed: the same observations, rewards, terminations,
truncations and info values, bit for bit (``tests/test_vector_env.py``), and every env
argument works as in the single env.

A step runs the envs' physics in one compiled loop (:mod:`skygrip_env.batch_physics`:
the rate loop, the mixer and ``mj_step`` of each env, threads optional) and, for the
one-flower tasks with state or goal observations, the rest of the step vectorized across
the envs (:mod:`skygrip_env.batch_task`). The mission and ``obs_mode="rgbd"`` run the rest
of their step per env with the single env's own code (the camera renders each env's image
in this process, one after another: rendering is the cost there, not the loop).

Autoreset follows Gymnasium: ``NEXT_STEP`` (default; the step after an episode ends
resets that env and returns its first observation, reward 0, its reset info),
``SAME_STEP`` (as stable-baselines3 expects: ``info["final_obs"]`` / ``info["final_info"]``
hold the ended episode's last ones) or ``DISABLED`` (``reset(options={"reset_mask": m})``).
Infos are Gymnasium's vector infos (an array per key, ``_key`` masks). As for every
``vector_entry_point``, Gymnasium's ``make_vec`` refuses ``wrappers=`` and
``vector_kwargs=`` here; wrap the vector env instead (``skygrip_env.vector_frames``).
"""

from __future__ import annotations

import gymnasium as gym
import numba
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, create_empty_array

from skygrip_env.batch_physics import BatchPhysics
from skygrip_env.batch_task import BatchTask
from skygrip_env.errors import ConfigError, check_int
from skygrip_env.registration import ENV_SPECS, MISSION_IDS

__all__ = ["SkyGripVectorEnv"]


class SkyGripVectorEnv(VectorEnv):
    """``num_envs`` envs of ``env_id`` in one process (see the module docstring).

    Args:
        env_id: a registered SkyGrip id.
        num_envs: how many envs (1-4096).
        autoreset_mode: Gymnasium's ``AutoresetMode`` (or its value, e.g. ``"SameStep"``).
        threads: threads the physics spreads the envs over: 1 (default) steps them in this thread;
            ``"auto"``: the cores (numba's ``NUMBA_NUM_THREADS``), at most one per env. Give a
            process no more threads than the cores it has to itself: numba's threads spin while
            they wait, and two processes with two threads each on two cores ran 5-13x slower.
        max_episode_steps: the truncation limit (default: the id's registered one).
        **env_kwargs: the single env's arguments, every one of them, as ``gym.make(id, **kw)``.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, env_id: str, num_envs: int = 1, *, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 threads: int | str = 1, max_episode_steps: int | None = None, **env_kwargs) -> None:
        if env_id not in ENV_SPECS:
            raise ConfigError(f"env_id={env_id!r} is not a SkyGrip id; choose one of {list(ENV_SPECS)}")
        self.num_envs = check_int("num_envs", num_envs, 1, 4096)
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ConfigError(f"autoreset_mode={autoreset_mode!r} is not allowed; choose one of "
                              f"{[m.value for m in AutoresetMode]}") from None
        cores = numba.config.NUMBA_NUM_THREADS
        if threads == "auto":
            threads = min(cores, self.num_envs)
        self.threads = check_int("threads", threads, 1, cores)
        registered = ENV_SPECS[env_id][1]
        self.max_episode_steps = registered if max_episode_steps is None else \
            check_int("max_episode_steps", max_episode_steps, 1, 10**9)
        self.envs = [gym.make(env_id, disable_env_checker=True, **env_kwargs).unwrapped for _ in range(self.num_envs)]
        first = self.envs[0]
        self.env_id, self.obs_mode = env_id, first.obs_mode
        self.render_mode = first.render_mode
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode,
                         "render_fps": first.metadata["render_fps"]}
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.physics = BatchPhysics(self.envs, self.threads)
        #: Whether the step after the physics is vectorized (the one-flower tasks, state or goal).
        self.vectorized = env_id not in MISSION_IDS and self.obs_mode in ("state", "goal")
        self.task = BatchTask(self.envs, self.physics, self.max_episode_steps) if self.vectorized else None
        self._obs = create_empty_array(self.single_observation_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Reset the envs (``seed``: None, an int ``s`` for seeds ``s + i``, or one per env); with
        ``options={"reset_mask": mask}`` only the masked ones (their other options go to each)."""
        seeds = [None] * self.num_envs if seed is None else \
            [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
        if len(seeds) != self.num_envs:
            raise ConfigError(f"seed: {len(seeds)} seeds for num_envs={self.num_envs}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,)
                  and mask.any()):
            raise ConfigError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) with a "
                              "True in it")
        infos: dict = {}
        for i in np.flatnonzero(mask):
            obs, info = self._reset_env(int(i), seeds[i], options or None)
            self._set_obs(int(i), obs)
            infos = self._add_info(infos, info, int(i))
        self._autoreset[mask] = False
        self._started = True
        return self._copy_obs(), infos

    def _reset_env(self, i: int, seed, options):
        obs, info = self.envs[i].reset(seed=seed, options=options)
        if self.vectorized:
            self.task.load(i)
        else:
            self.physics.reset_env(i)
        return obs, info

    # ------------------------------------------------------------------ step
    def step(self, actions):
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        n = self.num_envs
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise ConfigError("autoreset_mode=DISABLED: reset the ended envs (options={'reset_mask': ...}) "
                              "before stepping them again")
        resetting = self._autoreset.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(n, bool)
        active = ~resetting
        rewards, terminated, truncated = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        infos: dict = {}
        if active.any():
            infos, rewards, terminated, truncated = self._step_active(actions, active)
        for i in np.flatnonzero(resetting):
            obs, info = self._reset_env(int(i), None, None)
            self._set_obs(int(i), obs)
            infos = self._add_info(infos, info, int(i))
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            for i in np.flatnonzero(terminated | truncated):
                final = {"final_obs": self._row_obs(int(i)), "final_info": self._row_info(infos, int(i))}
                infos = self._add_info(infos, final, int(i))
                obs, info = self._reset_env(int(i), None, None)
                self._set_obs(int(i), obs)
                for key in list(infos):  # the top-level keys of env i become its reset info's
                    if not key.startswith("_") and key not in ("final_obs", "final_info") and key not in info:
                        infos[f"_{key}"][i] = False
                        _clear(infos, key, i)
                infos = self._add_info(infos, info, int(i))
        self._autoreset = terminated | truncated
        return self._copy_obs(), rewards, terminated, truncated, infos

    def _step_active(self, actions, active: np.ndarray):
        """The step of the ``active`` envs: returns (infos, rewards, terminated, truncated)."""
        n = self.num_envs
        if self.vectorized:
            a, applied, force = self.task.begin(actions, active)
            flower, room = self.physics.step(applied, active, force)
            obs, rewards, terminated, truncated, arrays = self.task.finish(a, flower, room, active)
            live = np.flatnonzero(active)
            if self.obs_mode == "goal":
                for key, value in obs.items():
                    self._obs[key][live] = value[live]
            else:
                self._obs[live] = obs[live]
            infos = {}
            idle = ~active
            any_idle = bool(idle.any())
            for key, value in arrays.items():
                infos[key] = value
                infos[f"_{key}"] = active.copy()
                if any_idle:
                    _clear(infos, key, idle)
            return infos, np.where(active, rewards, 0.0), terminated & active, truncated & active
        actions = np.asarray(actions)
        rows = {}
        applied = np.zeros((n, actions.shape[-1]))
        for i in np.flatnonzero(active):
            rows[i] = self.envs[i]._begin_step(actions[i])
            applied[i] = rows[i][1]
        flower, room = self.physics.step(applied, active)
        rewards, terminated, truncated = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        infos: dict = {}
        for i, (a, _) in rows.items():
            obs, rewards[i], terminated[i], env_truncated, info = self.envs[i]._finish_step(a, bool(flower[i]),
                                                                                            bool(room[i]))
            truncated[i] = env_truncated or (self.max_episode_steps is not None
                                             and self.envs[i]._steps >= self.max_episode_steps)
            self._set_obs(int(i), obs)
            infos = self._add_info(infos, info, int(i))
        return infos, rewards, terminated, truncated

    # ------------------------------------------------------------------ helpers
    def _set_obs(self, i: int, obs) -> None:
        if isinstance(obs, dict):
            for key, value in obs.items():
                self._obs[key][i] = value
        else:
            self._obs[i] = obs

    def _row_obs(self, i: int):
        if isinstance(self._obs, dict):
            return {key: value[i].copy() for key, value in self._obs.items()}
        return self._obs[i].copy()

    def _row_info(self, infos: dict, i: int) -> dict:
        """Env ``i``'s info as the single env gives it (from the vector infos)."""
        out = {}
        for key, value in infos.items():
            if key.startswith("_") or not infos.get(f"_{key}", np.zeros(self.num_envs, bool))[i]:
                continue
            if isinstance(value, dict):  # a nested info (the reset's "faults")
                out[key] = self._row_info(value, i)
                continue
            item = value[i]
            out[key] = item.copy() if isinstance(item, np.ndarray) else item.item() if isinstance(item, np.generic) \
                else item
        return out

    def _copy_obs(self):
        if isinstance(self._obs, dict):
            return {key: value.copy() for key, value in self._obs.items()}
        return self._obs.copy()

    def call(self, name: str, *args, **kwargs) -> tuple:
        """``name`` of every env: called with the arguments if it is a method, else its value."""
        out = []
        for env in self.envs:
            attr = getattr(env, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def get_attr(self, name: str) -> tuple:
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values) -> None:
        values = values if isinstance(values, (list, tuple)) else [values] * self.num_envs
        for env, value in zip(self.envs, values, strict=True):
            setattr(env, name, value)

    def set_start_spread(self, start_spread: float) -> None:
        """Every env's ``start_spread`` for the following resets (a curriculum's handle)."""
        for env in self.envs:
            env.set_start_spread(start_spread)

    def render(self):
        """Each env's ``render()`` (a tuple), with the envs' ``render_mode``."""
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs) -> None:
        for env in self.envs:
            env.close()


def _clear(infos: dict, key: str, rows) -> None:
    """Rows ``rows`` of ``infos[key]`` as Gymnasium leaves an env without the key: zero (None for objects)."""
    array = infos[key]
    if isinstance(array, dict):  # a nested info: each of its keys, and their masks
        for sub in [k for k in array if not k.startswith("_")]:
            array[f"_{sub}"][rows] = False
            _clear(array, sub, rows)
        return
    array[rows] = None if array.dtype == object else 0


def _factory(env_id: str):
    def make(num_envs: int = 1, **kwargs) -> SkyGripVectorEnv:
        return SkyGripVectorEnv(env_id, num_envs, **kwargs)
    make.__doc__ = f"A :class:`SkyGripVectorEnv` of {env_id} (its ``vector_entry_point``)."
    return make


hover = _factory("SkyGrip-Hover-v0")
approach = _factory("SkyGrip-Approach-v0")
align = _factory("SkyGrip-Align-v0")
pollinate = _factory("SkyGrip-Pollinate-v0")
