"""The dense reward's clearance and closing barriers (``clearance_reward``, ``closing_reward``):
plate geometry, formulas, default off."""

import math

import numpy as np
import pytest

from skygrip_env import ConfigError, facing_yaw, standoff_uav_pos, yaw_quat
from skygrip_env.geometry import plate_clearance
from skygrip_env.rewards import (
    CLEARANCE_MARGIN,
    CLOSING_MARGIN,
    CLOSING_RATE,
    clearance_penalty,
    closing_penalty,
)

# One head 10 cm ahead of the origin along +x, facing back toward it.
HEAD = [((0.10, 0.0, 0.0), (-1.0, 0.0, 0.0), 0.06)]


def _about_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_a_square_plate_facing_the_head_is_as_near_as_its_centre():
    assert plate_clearance(np.zeros(3), np.eye(3), HEAD) == pytest.approx(0.10)


@pytest.mark.parametrize("degrees", [10.0, 30.0, -30.0])
def test_a_tilted_plate_brings_a_corner_nearer_by_its_half_side_times_sin_tilt(degrees):
    tilt = math.radians(degrees)
    expected = 0.10 - 0.025 * abs(math.sin(tilt))
    assert plate_clearance(np.zeros(3), _about_y(tilt), HEAD) == pytest.approx(expected, abs=1e-12)


def test_the_penalty_is_zero_beyond_the_margin_and_grows_quadratically_inside():
    assert clearance_penalty(CLEARANCE_MARGIN, 2.0) == 0.0
    assert clearance_penalty(0.04, 2.0) == 0.0
    assert clearance_penalty(CLEARANCE_MARGIN / 2, 2.0) == pytest.approx(-0.5)
    assert clearance_penalty(0.0, 2.0) == pytest.approx(-2.0)
    assert clearance_penalty(-0.01, 2.0) < -2.0  # through the head: larger still
    assert clearance_penalty(0.0, 0.0) == 0.0


def _align_env_at_clearance(make_env, place_vehicle, hover_action, clearance, **kwargs):
    """Align, calm air, the end-effector level ``clearance`` m in front of the flower's face; one step."""
    env = make_env("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0, **kwargs)
    _, info = env.reset(seed=0)
    normal, target = info["target_normal"], info["target_pos"]
    standoff = env.unwrapped.standoff
    yaw = facing_yaw(normal)
    ee = target - (standoff - clearance) * normal
    place_vehicle(env, standoff_uav_pos(ee, yaw), yaw_quat(yaw))
    _, _, _, _, info = env.step(hover_action)
    return info


@pytest.mark.parametrize("clearance", [0.04, 0.02, 0.01])
def test_reward_clearance_follows_the_plate_clearance(make_env, place_vehicle, hover_action, clearance):
    info = _align_env_at_clearance(make_env, place_vehicle, hover_action, clearance, clearance_reward=2.0)
    assert info["ee_clearance"] == pytest.approx(clearance, abs=2e-3)
    # Level and facing the flower, the plate's corners are about as near as its centre.
    expected = -2.0 * max(0.0, 1.0 - info["ee_clearance"] / CLEARANCE_MARGIN) ** 2
    assert info["reward_clearance"] == pytest.approx(expected, abs=0.05)
    if clearance >= CLEARANCE_MARGIN + 0.005:
        assert info["reward_clearance"] == 0.0
    else:
        assert info["reward_clearance"] < 0.0


def test_the_barrier_is_off_by_default(make_env, place_vehicle, hover_action):
    info = _align_env_at_clearance(make_env, place_vehicle, hover_action, 0.01)
    assert info["reward_clearance"] == 0.0


@pytest.mark.parametrize("bad", [-0.5, 11.0, "strong"])
def test_clearance_reward_is_validated(make_env, bad):
    with pytest.raises(ConfigError, match="clearance_reward"):
        make_env("SkyGrip-Align-v0", clearance_reward=bad)


# ---------------------------------------------------------------- closing_reward
def test_the_closing_penalty_allows_three_times_the_clearance_beyond_a_centimetre():
    assert closing_penalty(0.24, 0.09, 10.0) == 0.0  # 3/s * 8 cm = 0.24 m/s allowed
    assert closing_penalty(0.34, 0.09, 10.0) == pytest.approx(-10.0 * 0.1 ** 2)
    assert closing_penalty(0.2, 0.005, 10.0) == pytest.approx(-10.0 * 0.2 ** 2)  # within 1 cm: no speed
    assert closing_penalty(-1.0, 0.0, 10.0) == 0.0  # backing off
    assert closing_penalty(5.0, 0.0, 0.0) == 0.0
    assert (CLOSING_RATE, CLOSING_MARGIN) == (3.0, 0.01)


def _align_env_closing(make_env, place_vehicle, hover_action, clearance, speed, **kwargs):
    """Align, calm air, the plate ``clearance`` m in front of the flower, moving ``speed`` m/s
    toward it (negative: away); one step."""
    env = make_env("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0, **kwargs)
    _, info = env.reset(seed=0)
    normal, target = info["target_normal"], info["target_pos"]
    yaw = facing_yaw(normal)
    ee = target - (env.unwrapped.standoff - clearance) * normal
    place_vehicle(env, standoff_uav_pos(ee, yaw), yaw_quat(yaw), vel=-speed * normal)
    _, _, _, _, info = env.step(hover_action)
    return info


def test_reward_closing_penalizes_an_arrival_too_fast_for_the_clearance_left(make_env, place_vehicle,
                                                                              hover_action):
    # 0.5 m/s toward the flower 10 cm out (PPO's arrivals on Approach): penalized as the formula says.
    info = _align_env_closing(make_env, place_vehicle, hover_action, 0.10, 0.5, closing_reward=10.0)
    expected = closing_penalty(0.5, info["ee_clearance"], 10.0)
    assert expected < -0.3
    assert info["reward_closing"] == pytest.approx(expected, rel=0.15)
    for clearance, speed in ((0.10, 0.1), (0.10, -0.5), (0.03, 0.0)):  # slow, backing off, holding
        info = _align_env_closing(make_env, place_vehicle, hover_action, clearance, speed,
                                  closing_reward=10.0)
        assert info["reward_closing"] == 0.0
    info = _align_env_closing(make_env, place_vehicle, hover_action, 0.10, 0.5)  # off by default
    assert info["reward_closing"] == 0.0


@pytest.mark.parametrize("bad", [-1.0, 101.0, "fast"])
def test_closing_reward_is_validated(make_env, bad):
    with pytest.raises(ConfigError, match="closing_reward"):
        make_env("SkyGrip-Align-v0", closing_reward=bad)
