"""The dense reward's facing term (``facing_reward``): formula, the plate's own normal, default off."""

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


@pytest.mark.parametrize("bad", [-0.1, 10.5, "yes"])
def test_facing_reward_is_validated(make_env, bad):
    with pytest.raises(ConfigError, match="facing_reward"):
        make_env("SkyGrip-Align-v0", facing_reward=bad)
