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
