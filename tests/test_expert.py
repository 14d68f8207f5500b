"""The expert agent solves seeded episodes of every env and keeps its API contract."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import skygrip_env
from skygrip_agents import ExpertAgent, ExpertSettings, settings_for_env
from skygrip_agents.control import HOVER_ACTION, DisturbanceObserver, QuadModel
from skygrip_env import ConfigError


def _run(env_id: str, seed: int, **env_kwargs):
    env = gym.make(env_id, **env_kwargs)
    unwrapped = env.unwrapped
    agent = ExpertAgent.for_env(env_id, unwrapped.obs_mode, unwrapped.action_mode, unwrapped.control_dt)
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    states = set()
    while True:
        action = agent.act(obs)
        assert action.shape == env.action_space.shape and action.dtype == np.float32
        assert env.action_space.contains(action)
        states.add(agent.fsm_state)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    env.close()
    return info, agent, states


def _assert_succeeded(info, context=()):
    """The episode ended because it succeeded: not on a crash, a contact or the time limit.

    ``info["is_success"]`` is the episode's success (held within the threshold for
    the hold time, no contact); ``termination_reason`` names why the env stopped it.
    """
    detail = (*context, info["termination_reason"], info["ee_error"])
    assert info["termination_reason"] == "success", detail
    assert info["is_success"], detail
    assert not info["flower_contact"], detail
    assert info["ee_error"] <= 0.05, detail


@pytest.mark.slow
@pytest.mark.parametrize("env_id", skygrip_env.TASK_IDS)  # the mission expert: tests/test_mission.py
@pytest.mark.parametrize("seed", [0, 1])
def test_expert_succeeds_without_contact(env_id, seed):
    info, agent, states = _run(env_id, seed)
    _assert_succeeded(info, (env_id, seed))
    assert info["ee_error"] < 0.03
    assert {"ALIGN", "HOLD"} <= states or {"ALIGN", "DONE"} <= states
    assert np.linalg.norm(agent.target_estimate - info["target_pos"]) < 1e-4  # state mode: observed


@pytest.mark.slow
def test_expert_goal_obs_mode_succeeds():
    info, agent, _ = _run("SkyGrip-Align-v0", 3, obs_mode="goal")
    _assert_succeeded(info)


def test_expert_is_deterministic_for_a_seed():
    env = gym.make("SkyGrip-Align-v0")
    actions = []
    for _ in range(2):
        agent = ExpertAgent.for_env("SkyGrip-Align-v0")
        obs, _ = env.reset(seed=7)
        agent.reset(seed=7)
        run = []
        for _ in range(20):
            a = agent.act(obs)
            run.append(a)
            obs, *_ = env.step(a)
        actions.append(np.array(run))
    np.testing.assert_array_equal(actions[0], actions[1])


def test_predict_is_sb3_compatible():
    env = gym.make("SkyGrip-Hover-v0")
    agent = ExpertAgent.for_env("SkyGrip-Hover-v0")
    obs, _ = env.reset(seed=0)
    action, state = agent.predict(obs, state=None, episode_start=np.array([True]), deterministic=True)
    assert state is None and env.action_space.contains(action)
    assert agent.fsm_state in {"SEARCH", "APPROACH", "ALIGN", "HOLD", "DONE", "RECOVER"}


def test_bad_settings_name_the_parameter():
    with pytest.raises(ConfigError, match="approach_speed"):
        ExpertSettings(approach_speed=-1.0)
    with pytest.raises(ConfigError, match="action_mode"):
        ExpertAgent(action_mode="velocity")
    with pytest.raises(ConfigError, match="obs_mode"):
        ExpertAgent(obs_mode="pixels")


@pytest.mark.slow
@pytest.mark.parametrize("env_id, seed", [("SkyGrip-Approach-v0", 0), ("SkyGrip-Approach-v0", 20),
                                          ("SkyGrip-Align-v0", 1)])
def test_expert_flies_from_the_camera_alone(env_id, seed):
    """obs_mode="rgbd": no target in the observation; perception finds and localizes it."""
    info, agent, states = _run(env_id, seed, obs_mode="rgbd")
    _assert_succeeded(info, (env_id, seed))
    assert np.linalg.norm(agent.target_estimate - info["target_pos"]) < 0.02
    if env_id == "SkyGrip-Approach-v0" and seed == 20:
        assert "SEARCH" in states  # this start has the flower out of view


def test_no_state_carries_over_between_episodes():
    """Episode B after episode A acts exactly like episode B with a fresh agent."""
    env = gym.make("SkyGrip-Align-v0")

    def actions(agent, seed, steps):
        obs, _ = env.reset(seed=seed)
        agent.reset(seed=seed)
        run = []
        for _ in range(steps):
            a = agent.act(obs)
            run.append(a)
            obs, *_ = env.step(a)
        return np.array(run)

    used = ExpertAgent.for_env("SkyGrip-Align-v0")
    actions(used, 1, 120)
    fresh = ExpertAgent.for_env("SkyGrip-Align-v0")
    np.testing.assert_array_equal(actions(used, 2, 30), actions(fresh, 2, 30))


@pytest.mark.slow
def test_sb3_evaluate_policy_scores_the_expert():
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    env = Monitor(gym.make("SkyGrip-Align-v0"))
    agent = ExpertAgent.for_env("SkyGrip-Align-v0")
    final_infos = []

    def record_episode_end(local_vars, _globals):
        if local_vars["done"]:
            final_infos.append(dict(local_vars["info"]))

    rewards, lengths = evaluate_policy(agent, env, n_eval_episodes=2, return_episode_rewards=True,
                                       callback=record_episode_end)
    assert len(rewards) == 2 and len(final_infos) == 2
    for info, length in zip(final_infos, lengths, strict=True):
        _assert_succeeded(info)  # it ends on success: not on a crash, a contact or truncation
        assert info["episode"]["l"] == length < 400
    with pytest.raises(ConfigError, match="batch of 2"):
        agent.predict(np.zeros((2, 32), dtype=np.float32))


def test_perception_setting_is_checked_in_every_obs_mode():
    with pytest.raises(ConfigError, match="perception"):
        ExpertSettings(perception="clasical")
    with pytest.raises(ConfigError, match="perception"):
        ExpertAgent.for_env("SkyGrip-Align-v0", "state", perception="yolo")
    assert ExpertSettings(perception="learned").perception == "learned"  # no torch needed to check it


def test_for_env_applies_the_task_preset_then_the_overrides():
    hover = settings_for_env("SkyGrip-Hover-v0")
    assert hover.free_space_target
    assert hover.fixed_target == (tuple(skygrip_env.HOVER_TARGET), tuple(skygrip_env.HOVER_NORMAL))
    assert settings_for_env("SkyGrip-Approach-v0") == ExpertSettings()
    align = settings_for_env("SkyGrip-Align-v0")  # holds closer under the barriers
    assert align.mppi.cost.barrier_position == 100.0 and align.mppi.cost.barrier_yaw == 24.0
    assert dataclasses.replace(align, mppi=ExpertSettings().mppi) == ExpertSettings()
    assert not settings_for_env("SkyGrip-Hover-v0", free_space_target=False).free_space_target
    agent = ExpertAgent.for_env("SkyGrip-Hover-v0", solve_every=2)
    assert agent.settings.solve_every == 2 and agent.settings.free_space_target
    with pytest.raises(ConfigError, match="bogus.*typo|typo.*bogus"):
        ExpertAgent.for_env("SkyGrip-Align-v0", bogus=1, typo=2)


def test_disturbance_observer_finds_a_constant_force():
    force = np.array([0.8, -0.5, 0.3])  # N, world
    plant, observer = QuadModel(0.02), DisturbanceObserver(0.02, gain=0.3, max_force=4.0)
    x = QuadModel.hover_state((0.0, 0.0, 1.0))
    u = np.array([HOVER_ACTION, 0.0, 0.0, 0.0])
    for _ in range(60):
        estimate = observer.update(x[:13])
        observer.record(x[:13], u)
        x = plant.step(x, u, external_force=force)
    np.testing.assert_allclose(estimate, force, atol=1e-3)
    np.testing.assert_allclose(DisturbanceObserver(0.02, 0.3, 0.5).update(x[:13]), 0.0)  # no step yet
    observer.reset()
    np.testing.assert_array_equal(observer.force, np.zeros(3))


def test_disturbance_observer_takes_the_first_steps_in_full():
    """A push present from the first step is estimated at once (the running mean of the misses),
    not at the steady gain's 30% a step: a gust at the start may leave no time to learn it."""
    force = np.array([1.5, 0.0, 0.0])
    plant, observer = QuadModel(0.02), DisturbanceObserver(0.02, gain=0.3, max_force=4.0)
    x = QuadModel.hover_state((0.0, 0.0, 1.0))
    u = np.array([HOVER_ACTION, 0.0, 0.0, 0.0])
    observer.update(x[:13])
    observer.record(x[:13], u)
    x = plant.step(x, u, external_force=force)
    np.testing.assert_allclose(observer.update(x[:13]), force, atol=0.02)  # one step: the whole force


def test_agents_use_only_the_public_env_api():
    """skygrip_agents imports skygrip_env's public names only: no submodules, no underscored names."""
    import ast
    from pathlib import Path

    import skygrip_agents

    root = Path(skygrip_agents.__file__).parent
    problems = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("skygrip_env"):
                if node.module != "skygrip_env":
                    problems.append(f"{path.name}: from {node.module} import ...")
                problems += [f"{path.name}: {a.name} is not in skygrip_env.__all__" for a in node.names
                             if a.name not in skygrip_env.__all__]
            elif isinstance(node, ast.Import):
                problems += [f"{path.name}: import {a.name}" for a in node.names
                             if a.name.startswith("skygrip_env.")]
    assert not problems, problems
