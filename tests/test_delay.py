"""The expert's command-delay estimate (skygrip_agents.delay) and its use under action latency."""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np
import pytest

import skygrip_env  # noqa: F401
from skygrip_agents import ExpertAgent
from skygrip_agents.control import MODEL_LAG_STEPS, CommandDelay, QuadModel
from skygrip_env import ConfigError


def _estimate_on_delayed_model(true_delay: int, steps: int = 120) -> int:
    """A plant that is the internal model with commands applied ``true_delay`` + the model's lag late."""
    rng = np.random.default_rng(true_delay)
    plant = QuadModel(0.02)
    x = QuadModel.hover_state((0.0, 0.0, 1.0))
    queue = deque([np.array([-0.282, 0.0, 0.0, 0.0])] * (true_delay + MODEL_LAG_STEPS))
    delay = CommandDelay(0.02)
    for _ in range(steps):
        delay.update(x[:13], float(x[13]), np.zeros(3))
        u = np.array([-0.282, *rng.uniform(-0.3, 0.3, 3)])
        delay.record(u)
        queue.append(u)
        x = plant.step(x, queue.popleft())
    return delay.delay


@pytest.mark.parametrize("true_delay", [0, 1, 2, 4])
def test_estimate_finds_the_delay_of_a_delayed_plant(true_delay):
    assert _estimate_on_delayed_model(true_delay) == true_delay


def test_prediction_rolls_over_the_commands_in_flight():
    delay = CommandDelay(0.02)
    x = QuadModel.hover_state()[:13]
    assert delay.predict(x, 10.0, np.zeros(3)) is x  # no delay: the measured state itself
    delay.delay = 2
    for u in ([0.1, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0]):
        delay.record(np.array(u))
    ahead = delay.predict(x, 10.0, np.zeros(3))
    assert ahead.shape == (14,) and ahead[5] > 0.0  # climbing under the extra thrust in flight
    # This step's command lands two steps late: the one acting now was sent two steps before it.
    np.testing.assert_allclose(delay.applied(), [0.1, 0.0, 0.0, 0.0])


def test_bad_settings_name_the_parameter():
    with pytest.raises(ConfigError, match="max_delay"):
        CommandDelay(0.02, max_delay=-1)
    with pytest.raises(ConfigError, match="max_delay"):
        ExpertAgent.for_env("SkyGrip-Align-v0", max_delay=50)


@pytest.mark.parametrize(("latency", "expected"), [(0.0, 0), (0.04, 2)])
def test_expert_estimates_the_env_latency(latency, expected):
    env = gym.make("SkyGrip-Align-v0", action_latency=latency)
    agent = ExpertAgent.for_env("SkyGrip-Align-v0")
    obs, _ = env.reset(seed=3001)
    agent.reset(3001)
    for _ in range(60):
        obs, _, terminated, truncated, _ = env.step(agent.act(obs))
        if terminated or truncated:
            break
    assert agent.command_delay == expected
    env.close()


@pytest.mark.parametrize(("latency", "expected"), [(0.0, 0), (0.04, 2), (0.08, 4)])
def test_delay_estimate_settles_and_stays(latency, expected):
    """The estimate changes only when another delay leads by the margin for `confirm` steps:
    in quiet flight (or after one jolt of the arm's reaction) it does not flicker."""
    env = gym.make("SkyGrip-Align-v0", action_latency=latency)
    agent = ExpertAgent.for_env("SkyGrip-Align-v0")
    for seed in (3000, 3001):
        obs, _ = env.reset(seed=seed)
        agent.reset(seed)
        history = []
        for _ in range(75):
            obs, _, terminated, truncated, _ = env.step(agent.act(obs))
            history.append(agent.command_delay)
            if terminated or truncated:
                break
        settled = history[history.index(expected):] if expected in history else []
        assert len(settled) > 40 and set(settled) == {expected}, history
    env.close()
