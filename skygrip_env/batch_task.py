"""One agent step of N one-flower envs (Hover, Approach, Align), vectorized across the envs.

What :meth:`SkyGripEnv.step <skygrip_env.core.SkyGripEnv.step>` does per env around the
physics, written once for the batch: the action's check and clip, the wind's drag, the
gusts, the termination reasons, the info, the hold and success, the reward terms and the
state observation. Each line mirrors the single env's arithmetic operation for operation
(elementwise, in the same order, no reordered sums), so the values are bit for bit the
single env's; ``tests/test_vector_env.py`` checks it over thousands of steps.

The head and plate clearances run compiled (:mod:`skygrip_env.batch_geometry`, which
reproduces CPython's ``math.hypot``). Per env, in Python, stays only what draws from the
env's own random generator in the single env's order (the gusts, the state noise), the
command delay and rotor faults, and the rare recovery from diverged physics. The batch
owns the step's state (time, hold, success, previous action, gusts); :meth:`BatchTask.load`
takes it from an env after its reset.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from skygrip_env import rewards
from skygrip_env import robot_spec as spec
from skygrip_env.batch_geometry import head_clearances, heads_array, plate_clearances
from skygrip_env.batch_physics import BatchPhysics
from skygrip_env.errors import ActionError
from skygrip_env.observation import ACTION_DIM, ROOM_HALF, ROOM_HEIGHT
from skygrip_env.termination import recover_from_divergence
from skygrip_env.wind import VERTICAL_GUST_FRACTION

__all__ = ["BatchTask", "step_info_keys"]

_REASONS = np.array([None, "non_finite", "flower_contact", "crash", "out_of_room"], dtype=object)
_pow = types.ExternalFunction("pow", types.float64(types.float64, types.float64))  # the C library's


@njit(cache=True)
def _pow_rows(x, exponent):  # pragma: no cover  (compiled)
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = _pow(x[i], exponent)
    return out


def _squares(x: np.ndarray) -> np.ndarray:
    """``pow(x, 2)`` elementwise: what ``np.float64 ** 2`` computes for the single env's scalar errors
    (numpy's array square is ``x * x``, which differs in the last bit for some values). The exponent
    is passed at run time so that the compiler keeps the call (it folds ``pow(x, 2.0)`` into ``x * x``)."""
    return _pow_rows(np.ascontiguousarray(x, dtype=np.float64), 2.0)


def _norm3(v: np.ndarray) -> np.ndarray:
    """Row norms of (N, 3): sqrt((x x + y y) + z z), as ``np.linalg.norm`` of one 3-vector sums."""
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row dot products of (N, 3) arrays, summed in ``np.dot``'s order for one 3-vector."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def step_info_keys(env) -> tuple[str, ...]:
    """The keys of a step's ``info`` of ``env`` (its reset info's, then the reward terms)."""
    base = ("is_success", "within_tolerance", "ee_error", "ee_clearance", "ee_pos", "target_pos",
            "target_normal", "uav_pos", "uav_quat", "arm_q", "flower_contact", "termination_reason", "time",
            "hold_time", "success_held", "wind_velocity")
    if env.reward_type == "sparse":
        return base + ("reward_sparse",)
    return base + tuple(rewards.goal_terms(0.0)) + rewards.OTHER_TERMS


class BatchTask:
    """The per-step state and arithmetic of N one-flower envs of one id (see the module docstring)."""

    def __init__(self, envs: list, physics: BatchPhysics, max_episode_steps: int | None) -> None:
        self.envs = list(envs)
        self.physics = physics
        first = self.envs[0]
        n = len(self.envs)
        self.obs_mode, self.reward_type = first.obs_mode, first.reward_type
        self.control_dt, self.threshold = first.control_dt, first.success_threshold
        self.hold_time, self.terminate_on_success = first.hold_time, first.terminate_on_success
        self.weights = (first.approach_reward, first.clearance_reward, first.facing_reward, first.closing_reward)
        self.limit = first._episode_limit()  # the registered length: the success bonus counts the steps left
        self.max_episode_steps = max_episode_steps  # the truncation (TimeLimit's)
        self.body, self.arm_qadr = first._body_id, list(first._arm_qadr)
        self.faults = first._faults is not None
        self.noise = first._observer.noise_std > 0.0
        self._index = first._observer._index
        self._low, self._high = first._observer.low, first._observer.high
        wind = first._wind
        self._decay = math.exp(-self.control_dt / wind.tau)
        # per env: fault randomization may draw each episode's gusts
        self.gust_std = np.full(n, wind.gust_std)
        self._scale = self.gust_std * math.sqrt(1.0 - self._decay * self._decay)
        self.time, self.steps = np.zeros(n), np.zeros(n, dtype=np.int64)
        self.prev_action, self.hold = np.zeros((n, ACTION_DIM)), np.zeros(n)
        self.succeeded = np.zeros(n, dtype=bool)
        self.target_pos, self.target_normal = np.zeros((n, 3)), np.zeros((n, 3))
        self.wind_mean, self.gust = np.zeros((n, 3)), np.zeros((n, 3))
        self.heads = np.zeros((n, len(first._head_fronts), 7))
        self._rngs = [e.np_random for e in self.envs]

    # ------------------------------------------------------------------ episodes
    def load(self, i: int) -> None:
        """Take env ``i``'s state after its reset (its data holds the first state of the episode)."""
        e, p = self.envs[i], self.physics
        self.time[i], self.steps[i] = e._time, e._steps
        self.prev_action[i], self.hold[i], self.succeeded[i] = e._prev_action, e._hold, e._succeeded
        self.target_pos[i], self.target_normal[i] = e._target_pos, e._target_normal
        self.wind_mean[i], self.gust[i] = e._wind.mean, e._wind.gust
        self.gust_std[i] = e._wind.gust_std
        self._scale[i] = e._wind.gust_std * math.sqrt(1.0 - self._decay * self._decay)
        self.heads[i] = heads_array(e._head_fronts)
        self._rngs[i] = e.np_random  # a seeded reset replaces it
        d = e.data
        p.qpos[i], p.qvel[i] = d.qpos, d.qvel
        p.ee[i], p.ee_mat[i], p.body_mat[i] = d.site_xpos[e._ee_site], d.site_xmat[e._ee_site], d.xmat[self.body]
        p.reset_env(i)

    # ------------------------------------------------------------------ before the physics
    def begin(self, actions, active: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The checked actions (N, 6), the ones that reach the vehicles and the drag force on each
        airframe (N, 3), for :meth:`BatchPhysics.step`."""
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (len(self.envs), ACTION_DIM):
            raise ActionError(f"actions have shape {a.shape}; expected ({len(self.envs)}, {ACTION_DIM}) in [-1, 1]")
        bad = ~np.isfinite(a).all(axis=1) & active
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ActionError(f"action={a[i].tolist()} of env {i} holds NaN or inf; expected finite values in "
                              "[-1, 1]")
        a = np.minimum(np.maximum(a, -1.0), 1.0)
        rel = self.physics.qvel[:, 0:3] - (self.wind_mean + self.gust)
        force = (-(spec.DRAG_LINEAR + spec.DRAG_QUADRATIC * _norm3(rel)))[:, None] * rel
        applied = a
        if self.faults:
            applied = a.copy()
            for i in np.flatnonzero(active):
                applied[i] = self.envs[i]._faults.command(a[i], float(self.time[i]))
        return a, applied, force

    # ------------------------------------------------------------------ after the physics
    def finish(self, a: np.ndarray, flower: np.ndarray, room: np.ndarray, active: np.ndarray):
        """Everything after the physics; returns (obs, reward, terminated, truncated, info arrays) of
        the active envs' rows (the others' rows are left for the caller to fill)."""
        p, live = self.physics, np.flatnonzero(active)
        self.time[live] += self.control_dt
        self.steps[live] += 1
        gusty = live[self.gust_std[live] != 0.0]
        if gusty.size:
            raw = np.zeros((len(self.envs), 3))
            rngs = self._rngs
            for i in gusty.tolist():
                raw[i] = rngs[i].standard_normal(3)
            noise = raw * self._scale[:, None]
            noise[:, 2] *= VERTICAL_GUST_FRACTION
            gust = self._decay * self.gust + noise
            self.gust[gusty] = gust[gusty]
        qpos, qvel = p.qpos, p.qvel
        non_finite = ~np.isfinite(qpos).all(axis=1) | ~np.isfinite(qvel).all(axis=1) | (p.warnings > 0).any(axis=1)
        for i in np.flatnonzero(non_finite & active):  # diverged: keep the observation finite (rare)
            e = self.envs[i]
            recover_from_divergence(e.model, e.data)
            d = e.data
            qpos[i], qvel[i] = d.qpos, d.qvel
            p.ee[i], p.ee_mat[i], p.body_mat[i] = d.site_xpos[e._ee_site], d.site_xmat[e._ee_site], d.xmat[self.body]
        x, y, z = p.qpos[:, 0], p.qpos[:, 1], p.qpos[:, 2]
        outside = (np.abs(x) > ROOM_HALF) | (np.abs(y) > ROOM_HALF) | (z > ROOM_HEIGHT) | (z < 0.0)
        flipped = p.body_mat[:, 8] < 0.0
        # The reason's code (_REASONS), in termination_reason's priority: later assignments win.
        code = np.where(flipped, 3, 0)
        code[outside] = 4
        code[room] = 3
        code[flower] = 2
        code[non_finite] = 1
        failed = code > 0
        prev, self.prev_action = self.prev_action, np.where(active[:, None], a, self.prev_action)
        ee = p.ee.copy()
        diff = ee - self.target_pos
        error = _norm3(diff)
        within = (error <= self.threshold) & ~flower
        self.hold = np.where(active, np.where(within, self.hold + self.control_dt, 0.0), self.hold)
        just = within & ~self.succeeded & (self.hold >= self.hold_time - 1e-9) & active
        self.succeeded = np.where(active, (self.succeeded | just) & ~failed, self.succeeded)
        clearance = head_clearances(ee, self.heads, active)
        info = {
            "is_success": self.succeeded.copy(), "within_tolerance": within, "ee_error": error,
            "ee_clearance": clearance, "ee_pos": ee, "target_pos": self.target_pos.copy(),
            "target_normal": self.target_normal.copy(), "uav_pos": p.qpos[:, 0:3].copy(),
            "uav_quat": p.qpos[:, 3:7].copy(), "arm_q": p.qpos[:, self.arm_qadr].copy(),
            "flower_contact": flower.copy(), "termination_reason": _REASONS[code], "time": self.time.copy(),
            "hold_time": self.hold.copy(), "success_held": self.succeeded.copy(),
            "wind_velocity": self.wind_mean + self.gust,
        }
        terms = self._reward_terms(info, a, prev, failed, just, active)
        reward = np.zeros(len(self.envs))
        for term in terms.values():  # summed in the single env's order
            reward = reward + term
        info.update(terms)
        obs = self._observation(ee, live)
        terminated = failed | (self.terminate_on_success & self.succeeded)
        info["termination_reason"][~failed & self.succeeded & self.terminate_on_success] = "success"
        truncated = self.steps >= self.max_episode_steps if self.max_episode_steps else \
            np.zeros(len(self.envs), dtype=bool)
        return obs, reward, terminated, truncated, info

    def _reward_terms(self, info: dict, a: np.ndarray, prev: np.ndarray, failed: np.ndarray, just: np.ndarray,
                      active: np.ndarray) -> dict[str, np.ndarray]:
        """The reward terms (arrays), in the single env's order (``_get_reward``)."""
        approach, clear_w, facing_w, closing_w = self.weights
        if self.obs_mode == "goal":  # from the float32 goals the agent sees
            f32 = np.float32
            error = rewards.goal_error(info["ee_pos"].astype(f32), info["target_pos"].astype(f32))
        else:
            error = info["ee_error"]
        if self.reward_type == "sparse":
            success = (error <= self.threshold) & ~info["flower_contact"]
            return {"reward_sparse": np.where(success, 0.0, -1.0)}
        p = self.physics
        tilt = 1.0 - p.body_mat[:, 8]
        zeros = np.zeros(len(self.envs))
        clearance_term, closing_term, facing_term = zeros, zeros, zeros
        if clear_w != 0.0 or closing_w != 0.0:
            plate = plate_clearances(info["ee_pos"], p.ee_mat, self.heads, active)
            speed = -_dot3(p.qvel[:, 0:3], self.target_normal)
            if clear_w != 0.0:
                inside = np.maximum(0.0, 1.0 - plate / rewards.CLEARANCE_MARGIN)
                clearance_term = -clear_w * inside * inside
            if closing_w != 0.0:
                excess = np.maximum(0.0, speed - rewards.CLOSING_RATE * np.maximum(0.0, plate - rewards.CLOSING_MARGIN))
                closing_term = -closing_w * excess * excess
        if facing_w != 0.0:
            plate_normal = p.ee_mat[:, [0, 3, 6]]  # the tip frame's x (the site's rotation's first column)
            cos = -_dot3(plate_normal, self.target_normal) / np.maximum(
                _norm3(plate_normal) * _norm3(self.target_normal), 1e-12)
            facing_term = -facing_w * (1.0 - cos)
        success_term = np.where(just, self._success_bonus(), 0.0)
        terms = dict(rewards.goal_terms(error, approach, square=_squares))
        terms.update({
            "reward_action_rate": -0.02 * np.sum((a - prev) ** 2, axis=1),
            "reward_tilt": -0.1 * tilt,
            "reward_clearance": clearance_term,
            "reward_facing": facing_term,
            "reward_closing": closing_term,
            "reward_failure": np.where(failed, -10.0, 0.0),
            "reward_success": success_term,
        })
        return {k: np.asarray(v, dtype=np.float64) for k, v in terms.items()}

    def _success_bonus(self) -> np.ndarray:
        """``reward_success`` of the step whose hold completes, per env (``_success_reward``)."""
        approach = self.weights[0]
        if not (self.terminate_on_success and self.limit):
            return np.full(len(self.envs), rewards.success_bonus(None))
        left = np.maximum(self.limit - self.steps, 0)
        return np.maximum(rewards.success_bonus(None), rewards.max_goal_reward(approach) * left)

    def _observation(self, ee: np.ndarray, live: np.ndarray):
        """The state observations (float32, (N, size)) or the goal dicts' arrays, as ``StateObserver``."""
        p = self.physics
        parts = [p.qpos, p.qvel, ee, self.prev_action]
        if self.obs_mode == "state":
            parts.append(self.target_pos - ee)
        parts.append(self.target_normal)
        state = np.concatenate(parts, axis=1)[:, self._index]
        if self.noise:
            for i in live:
                state[i] = self.envs[i]._observer._add_noise(state[i], self._rngs[i])
        np.maximum(state, self._low, out=state)
        np.minimum(state, self._high, out=state)
        state = state.astype(np.float32)
        if self.obs_mode == "goal":
            return {"observation": state, "achieved_goal": ee.astype(np.float32),
                    "desired_goal": self.target_pos.astype(np.float32)}
        return state
