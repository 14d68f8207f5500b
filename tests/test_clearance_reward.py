"""The dense reward's clearance barrier (``clearance_reward``): plate geometry, formula, default off."""

import math

import numpy as np
import pytest

from skygrip_env import ConfigError, facing_yaw, standoff_uav_pos, yaw_quat
from skygrip_env.geometry import plate_clearance
from skygrip_env.rewards import CLEARANCE_MARGIN, clearance_penalty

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
