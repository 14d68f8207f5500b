"""The dense reward's facing and approach terms (``facing_reward``, ``approach_reward``), off by default."""

import math

import numpy as np
import pytest

from skygrip_env import ConfigError, facing_yaw, standoff_uav_pos, yaw_quat
from skygrip_env.rewards import facing_penalty


def test_the_penalty_is_one_minus_cos_of_the_angle_to_the_direction_into_the_flower():
    normal = np.array([-1.0, 0.0, 0.0])  # the flower faces -x: the plate must point +x
    assert facing_penalty(np.array([1.0, 0.0, 0.0]), normal, 1.0) == pytest.approx(0.0)
    turned = np.array([math.cos(0.5), math.sin(0.5), 0.0])
    assert facing_penalty(turned, normal, 2.0) == pytest.approx(-2.0 * (1.0 - math.cos(0.5)))
    assert facing_penalty(np.array([0.0, 3.0, 0.0]), normal, 1.0) == pytest.approx(-1.0)  # any length
    assert facing_penalty(-np.array([1.0, 0.0, 0.0]), normal, 1.0) == pytest.approx(-2.0)  # turned away
    assert facing_penalty(turned, normal, 0.0) == 0.0


def _align_env_turned(make_env, place_vehicle, hover_action, degrees, **kwargs):
    """Align, calm air, the vehicle at the standoff turned ``degrees`` from facing the flower; one step."""
    env = make_env("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0, **kwargs)
    _, info = env.reset(seed=0)
    normal, target = info["target_normal"], info["target_pos"]
    yaw = facing_yaw(normal) + math.radians(degrees)
    place_vehicle(env, standoff_uav_pos(target, yaw), yaw_quat(yaw))
    _, _, _, _, info = env.step(hover_action)
    return info


@pytest.mark.parametrize("degrees", [0.0, 20.0, -45.0])
def test_reward_facing_follows_the_vehicles_heading_off_the_flower(make_env, place_vehicle, hover_action,
                                                                  degrees):
    info = _align_env_turned(make_env, place_vehicle, hover_action, degrees, facing_reward=1.5)
    # The arm turns the plate only about the body's x axis, its normal: the plate faces where
    # the body does (level, one step after placing it).
    expected = -1.5 * (1.0 - math.cos(math.radians(degrees)))
    assert info["reward_facing"] == pytest.approx(expected, abs=0.01)
    assert info["reward_facing"] <= 0.0


def test_the_facing_term_is_off_by_default(make_env, place_vehicle, hover_action):
    info = _align_env_turned(make_env, place_vehicle, hover_action, 45.0)
    assert info["reward_facing"] == 0.0


def test_the_approach_term_slopes_out_to_metres_and_is_recomputed_for_relabelled_goals(make_env):
    from skygrip_env.rewards import goal_terms

    far = goal_terms(np.array([1.5, 3.0]), approach=0.5)
    assert far["reward_distance"][0] < 1e-3  # the distance term is flat out there
    assert far["reward_approach"] == pytest.approx(0.5 * (1.0 - np.tanh(np.array([1.5, 3.0]) / 2.0)))
    assert far["reward_approach"][0] - far["reward_approach"][1] > 0.1  # ... this one is not
    assert goal_terms(np.array([1.5]))["reward_approach"] == 0.0  # off by default
    env = make_env("SkyGrip-Approach-v0", obs_mode="goal", approach_reward=0.5)
    obs, _ = env.reset(seed=3)
    for _ in range(3):
        obs, reward, _, _, info = env.step(env.action_space.sample() * 0.0)
    assert info["reward_approach"] > 0.0
    recomputed = env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
    assert recomputed == pytest.approx(reward, abs=1e-9)
    moved = 2.0 * obs["desired_goal"] - obs["achieved_goal"]  # a relabelled goal twice as far
    assert env.unwrapped.compute_reward(obs["achieved_goal"], moved, info) < reward


@pytest.mark.parametrize(("key", "bad"), [("facing_reward", -0.1), ("facing_reward", 10.5),
                                          ("facing_reward", "yes"), ("approach_reward", -1.0),
                                          ("approach_reward", 11.0)])
def test_the_weights_are_validated(make_env, key, bad):
    with pytest.raises(ConfigError, match=key):
        make_env("SkyGrip-Approach-v0", **{key: bad})
