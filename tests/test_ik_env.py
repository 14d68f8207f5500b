"""The agents' arm kinematics agree with the simulated robot.

Fails (never skips) while ``SkyGrip-Align-v0`` is not registered: the expert
agent relies on this agreement.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import skygrip_env  # noqa: F401  (registers the SkyGrip-* ids)
from skygrip_agents.control import ik
from skygrip_env import quat_to_mat, state_layout

_ENV_ID = "SkyGrip-Align-v0"
_LAYOUT = state_layout("state")
_Q = _LAYOUT.arm_q
_EE_POS = _LAYOUT.ee_pos


def _predicted_ee(obs: np.ndarray, info: dict) -> np.ndarray:
    """``x_e = p_wb + R_wb @ p_arm(q)`` from the pose in ``info`` and q in ``obs``."""
    R_wb = quat_to_mat(info["uav_quat"])
    return np.asarray(info["uav_pos"]) + R_wb @ ik.forward_kinematics(obs[_Q])


def test_info_ee_pos_matches_forward_kinematics():
    env = gym.make(_ENV_ID, obs_mode="state")
    try:
        env.action_space.seed(0)
        for seed in (0, 1):
            obs, info = env.reset(seed=seed)
            for step in range(25):
                # float32 q in obs: 1e-7 rad x 0.3 m arm is far below 1e-5 m.
                np.testing.assert_allclose(
                    info["ee_pos"],
                    _predicted_ee(obs, info),
                    atol=1e-5,
                    err_msg=f"seed {seed}, step {step}",
                )
                np.testing.assert_allclose(obs[_EE_POS], info["ee_pos"], atol=1e-5)
                action = 0.3 * env.action_space.sample()
                obs, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    break
    finally:
        env.close()
