"""The reward of one env step: dense or sparse terms, and the goal-conditioned ``compute_reward``.

A mixin of :class:`~skygrip_env.core.SkyGripEnv` (it reads the env's model, data and
settings); the terms themselves are :mod:`skygrip_env.rewards`. ``info["reward_<term>"]``
holds each term and the reward is their sum.
"""

from __future__ import annotations

import numpy as np

from skygrip_env import rewards
from skygrip_env.geometry import plate_clearance


class StepReward:
    """The step reward of :class:`~skygrip_env.core.SkyGripEnv` (see the module docstring)."""

    def _success_reward(self, just_succeeded: bool) -> float:
        if not just_succeeded:
            return 0.0
        limit = self._episode_limit()
        if not (self.terminate_on_success and limit):
            return rewards.success_bonus(None)
        return rewards.success_bonus(max(limit - self._steps, 0), self.approach_reward)

    def _get_reward(self, info: dict, a: np.ndarray, prev_action: np.ndarray, failed: bool,
                    just_succeeded: bool):
        if self.obs_mode == "goal":
            # From the float32 goals the agent sees, so that compute_reward(achieved_goal,
            # desired_goal, info) reproduces this reward exactly (SB3's checker and HER need it).
            f32 = np.float32
            error = rewards.goal_error(info["ee_pos"].astype(f32), info["target_pos"].astype(f32))
        else:
            error = np.asarray(info["ee_error"])
        if self.reward_type == "sparse":
            success = error <= self.success_threshold and not info["flower_contact"]
            terms = {"reward_sparse": 0.0 if success else -1.0}
        else:
            tilt = 1.0 - float(self.data.xmat[self._body_id][8])
            clearance, closing = self._barrier_terms()
            terms = {
                **rewards.goal_terms(error, self.approach_reward),
                **rewards.other_terms(a, prev_action, tilt, failed, self._success_reward(just_succeeded),
                                      clearance=clearance, facing=self._facing_term(), closing=closing),
            }
        terms = {k: float(v) for k, v in terms.items()}
        return float(sum(terms.values())), terms

    def _barrier_terms(self) -> tuple[float, float]:
        """``(reward_clearance, reward_closing)``: the barriers on the plate's clearance and on the
        speed toward the target flower, from one plate clearance (both 0 without their weights)."""
        if self.clearance_reward == 0.0 and self.closing_reward == 0.0:
            return 0.0, 0.0
        d = self.data
        clearance = plate_clearance(d.site_xpos[self._ee_site], d.site_xmat[self._ee_site], self._head_fronts)
        speed = -float(np.dot(d.qvel[0:3], self._target_normal))
        return (rewards.clearance_penalty(clearance, self.clearance_reward),
                rewards.closing_penalty(speed, clearance, self.closing_reward))

    def _facing_term(self) -> float:
        """``reward_facing``: the plate's normal against the flower's (0 without the weight)."""
        if self.facing_reward == 0.0:
            return 0.0
        plate_normal = self.data.site_xmat[self._ee_site].reshape(3, 3)[:, 0]  # the tip frame's x
        return rewards.facing_penalty(plate_normal, self._target_normal, self.facing_reward)

    def _compute_reward(self, achieved_goal, desired_goal, info):
        """Goal-conditioned reward (obs_mode="goal"), vectorized over leading dims.

        Goal-dependent terms are recomputed from the goals; the others (and, for
        the sparse reward, ``flower_contact``) are read from ``info`` (a dict, or
        an array/list of dicts as HER passes them). Terms are added in the order
        of :meth:`_get_reward`, so the step reward is reproduced exactly.
        """
        error = rewards.goal_error(achieved_goal, desired_goal)

        def from_info(key: str) -> np.ndarray:
            if isinstance(info, dict):
                return np.asarray(info.get(key, 0.0), dtype=np.float64)
            return np.array([i.get(key, 0.0) for i in info], dtype=np.float64).reshape(error.shape)

        if self.reward_type == "sparse":
            failed = (error > self.success_threshold) | (from_info("flower_contact") > 0.0)
            return -failed.astype(np.float64)
        reward = 0.0
        for term in rewards.goal_terms(error, self.approach_reward).values():
            reward = reward + term
        for key in rewards.OTHER_TERMS:
            reward = reward + from_info(key)
        return reward
