"""A user's own agents, as ``--agent py:user_agents:hover`` builds them (tests put this folder on sys.path)."""

from __future__ import annotations

import numpy as np

from skygrip_env import robot_spec as spec


class Hover:
    """Hover thrust, level, arm centred: a user's agent that satisfies skygrip_agents.Agent."""

    def reset(self, seed=None) -> None:
        self.steps = 0

    def act(self, obs) -> np.ndarray:
        action = np.zeros(6, dtype=np.float32)
        action[0] = spec.thrust_to_action(spec.HOVER_THRUST)
        return action


def hover(env):
    return Hover()


def not_an_agent(env):
    return object()


class Pusher:
    """Flies the end-effector at ``speed`` toward a point ``depth`` behind the flower's face (rates
    mode, state observations): an agent that would touch the flower every time."""

    def __init__(self, depth: float = 0.10, speed: float = 0.6) -> None:
        from skygrip_env import state_layout

        self.depth, self.speed, self.layout = depth, speed, state_layout("state")

    def reset(self, seed=None) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        from skygrip_env import quat_to_mat

        lay, s = self.layout, np.asarray(obs, dtype=float)
        v, ee = s[lay.uav_vel], s[lay.ee_pos]
        normal = s[lay.target_normal]
        goal = ee + s[lay.target_rel] - (0.04 + self.depth) * normal
        v_des = 2.0 * (goal - ee)
        speed = float(np.linalg.norm(v_des))
        if speed > self.speed:
            v_des *= self.speed / speed
        force = spec.TOTAL_MASS * (3.0 * (v_des - v) + np.array([0.0, 0.0, spec.GRAVITY]))
        rot = quat_to_mat(s[lay.uav_quat])
        rates = rot.T @ (8.0 * np.cross(rot[:, 2], force / np.linalg.norm(force)))
        action = np.zeros(6, dtype=np.float32)
        action[0] = spec.thrust_to_action(float(np.clip(force @ rot[:, 2], 0.0, spec.MAX_COLLECTIVE_THRUST)))
        action[1:3] = rates[0:2] / spec.MAX_BODY_RATES[0:2]
        return np.clip(action, -1.0, 1.0)


def pusher(env):
    return Pusher()
