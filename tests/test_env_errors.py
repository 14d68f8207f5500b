"""Bad input and diverging physics: named errors, never a crash; the env stays usable."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from skygrip_env import ENV_IDS, ActionError, ConfigError, SkyGripError


@pytest.mark.parametrize(
    "action",
    [np.full(6, np.nan), np.array([0, 0, np.inf, 0, 0, 0]), np.array([0, 0, 0, 0, 0, -np.inf]),
     np.zeros(5), np.zeros(7), np.zeros((2, 6)), np.zeros(()), [0.0] * 4],
    ids=["nan", "inf", "-inf", "short", "long", "batched", "scalar", "list4"],
)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_actions_raise_action_error(env_id, action, make_env):
    env = make_env(env_id)
    env.reset(seed=0)
    with pytest.raises(ActionError, match="action"):
        env.step(action)
    env.step(np.zeros(6))  # still usable


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_out_of_range_actions_are_clipped(env_id, make_env):
    env_a, env_b = make_env(env_id), make_env(env_id)
    env_a.reset(seed=0)
    env_b.reset(seed=0)
    big = np.array([5.0, -3.0, 2.0, -9.0, 4.0, -4.0])
    np.testing.assert_array_equal(env_a.step(big)[0], env_b.step(np.clip(big, -1, 1))[0])


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"wind_speed": -1}, "wind_speed"),
        ({"wind_speed": float("nan")}, "wind_speed"),
        ({"obs_mode": "foo"}, "obs_mode"),
        ({"action_mode": "attitude"}, "action_mode"),
        ({"reward_type": "shaped"}, "reward_type"),
        ({"render_mode": "rgbd_array"}, "render_mode"),  # "human" is gym.make's: HumanRendering
        ({"image_width": 0}, "image_width"),
        ({"image_height": 10_000}, "image_height"),
        ({"image_width": 64.5}, "image_width"),
        ({"render_width": True}, "render_width"),
        ({"physics_rate": 500.0, "control_rate": 30.0}, "control_rate"),
        ({"physics_rate": 50.0}, "physics_rate"),
        ({"control_rate": 1000.0}, "control_rate"),
        ({"num_flowers": 0}, "num_flowers"),
        ({"num_flowers": 2.0}, "num_flowers"),
        ({"standoff": -0.01}, "standoff"),
        ({"success_threshold": 0.0}, "success_threshold"),
        ({"hold_time": -1.0}, "hold_time"),
        ({"gust_std": 10.0}, "gust_std"),
        ({"gust_time_constant": 0.0}, "gust_time_constant"),
        ({"state_noise_std": "high"}, "state_noise_std"),
        ({"depth_noise_std": 1.0}, "depth_noise_std"),
        ({"depth_missing_prob": 1.0}, "depth_missing_prob"),
        ({"render_shadows": "yes"}, "render_shadows"),
        ({"terminate_on_success": 1}, "terminate_on_success"),
        ({"start_spread": 1.5}, "start_spread"),
        ({"start_spread": -0.1}, "start_spread"),
        ({"wind_sped": 1.0}, "wind_sped"),
        ({"frame_skip": 5}, "frame_skip"),
    ],
)
@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")  # gym.make's own warning
def test_bad_arguments_raise_config_error_naming_the_parameter(env_id, kwargs, name):
    with pytest.raises(ConfigError) as caught:
        gym.make(env_id, **kwargs)
    assert name in str(caught.value)
    assert isinstance(caught.value, SkyGripError) and isinstance(caught.value, ValueError)


def test_unknown_argument_suggests_the_close_one():
    with pytest.raises(ConfigError, match="wind_speed"):
        gym.make("SkyGrip-Align-v0", wind_sped=1.0)


@pytest.mark.parametrize("physics_rate", [200.0, 1000.0])
def test_valid_rates_set_the_timesteps(physics_rate, make_env):
    env = make_env("SkyGrip-Align-v0", physics_rate=physics_rate, control_rate=25.0)
    assert env.unwrapped.model.opt.timestep == pytest.approx(1.0 / physics_rate)
    assert env.unwrapped.control_dt == pytest.approx(0.04)
    assert env.metadata["render_fps"] == 25


def _diverge(env, how: str) -> None:
    model, data = env.unwrapped.model, env.unwrapped.data
    if how == "huge_qvel":
        data.qvel[:] = 1e30
    elif how == "nan_qvel":
        data.qvel[0] = np.nan
    elif how == "nan_qpos":
        data.qpos[2] = np.nan
    elif how == "huge_torque":  # body torque: the env rewrites only the force part (drag)
        data.xfrc_applied[model.body("quadrotor/uav").id, 3:6] = 1e30
    else:
        raise AssertionError(how)


@pytest.mark.parametrize("how", ["huge_qvel", "nan_qvel", "nan_qpos", "huge_torque"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_diverging_physics_ends_the_episode_cleanly(env_id, how, make_env, hover_action):
    env = make_env(env_id)
    fresh = make_env(env_id)
    env.reset(seed=0)
    env.step(hover_action)
    _diverge(env, how)
    obs, reward, terminated, truncated, info = env.step(hover_action)
    assert terminated and info["termination_reason"] == "non_finite"
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    assert np.isfinite(reward)
    for key in ("ee_pos", "uav_pos", "uav_quat", "ee_error"):
        assert np.all(np.isfinite(info[key])), key
    # reset() gives exactly the start a fresh env gives, and the episode runs on.
    obs, _ = env.reset(seed=5)
    np.testing.assert_array_equal(obs, fresh.reset(seed=5)[0])
    for _ in range(3):
        obs, _, terminated, _, info = env.step(hover_action)
        assert not terminated, info["termination_reason"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_diverging_physics_in_rgbd_mode(env_id, make_env, hover_action):
    env = make_env(env_id, obs_mode="rgbd")
    env.reset(seed=0)
    _diverge(env, "huge_qvel")
    obs, _, terminated, _, info = env.step(hover_action)
    assert terminated and info["termination_reason"] == "non_finite"
    assert env.observation_space.contains(obs)


def test_step_before_reset_is_refused(make_env):
    env = make_env("SkyGrip-Align-v0")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(6))
    with pytest.raises(gym.error.ResetNeeded):
        env.unwrapped.step(np.zeros(6))
