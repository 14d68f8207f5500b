"""The fault kwargs: off by default, each one does what its row says, bad values are named."""

from __future__ import annotations

import numpy as np
import pytest

from skygrip_env import ConfigError, robot_spec, state_layout

CALM = dict(wind_speed=0.0, gust_std=0.0)


def _hover(steps, env, hover_action, place_vehicle):
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5))
    infos = []
    for _ in range(steps):
        *_, info = env.step(hover_action)
        infos.append(info)
    return infos


def test_rotor_loss_of_effectiveness_from_its_fault_time(make_env, hover_action, place_vehicle):
    nominal = _hover(40, make_env("SkyGrip-Hover-v0", **CALM), hover_action, place_vehicle)
    env = make_env("SkyGrip-Hover-v0", rotor_efficiency=(0.5, 1.0, 1.0, 1.0), rotor_fault_time=0.4, **CALM)
    faulty = _hover(40, env, hover_action, place_vehicle)
    # Before 0.4 s (20 steps) the same flight; after it, rotor 0 (front left) is weak: the vehicle tilts.
    np.testing.assert_allclose(faulty[18]["uav_pos"], nominal[18]["uav_pos"], atol=1e-9)
    assert np.abs(faulty[-1]["uav_quat"] - nominal[-1]["uav_quat"]).max() > 0.01
    gains = env.unwrapped.model.actuator_gainprm[:4, 0]
    np.testing.assert_allclose(gains, [0.5, 1.0, 1.0, 1.0])
    env.reset(seed=1)  # a new episode starts healthy
    np.testing.assert_allclose(env.unwrapped.model.actuator_gainprm[:4, 0], 1.0)


def test_action_latency_delays_the_command(make_env, hover_action, place_vehicle):
    vz = state_layout("state").uav_vel.start + 2

    def climb(latency):
        env = make_env("SkyGrip-Hover-v0", action_latency=latency, **CALM)
        env.reset(seed=0)
        place_vehicle(env, (0.0, 0.0, 1.5))
        up = hover_action.copy()
        up[0] += 0.3
        return [float(env.step(up)[0][vz]) for _ in range(4)]

    prompt, late = climb(0.0), climb(0.04)  # 40 ms = 2 agent steps at 50 Hz
    assert prompt[1] > 0.02  # the climb starts at once (behind the 30 ms motor lag)
    assert abs(late[1]) < 0.2 * prompt[1]  # two steps later it still flies the old command
    assert late[3] > 0.5 * prompt[1]  # then it climbs


def test_mass_scale_is_unknown_to_the_autopilot(make_env, hover_action, place_vehicle):
    env = make_env("SkyGrip-Hover-v0", mass_scale=1.5, **CALM)
    body = env.unwrapped.model.body("quadrotor/uav").id
    assert env.unwrapped.model.body_mass[body] == pytest.approx(1.5 * robot_spec.BODY_MASS)
    infos = _hover(15, env, hover_action, place_vehicle)
    assert infos[-1]["uav_pos"][2] < 1.5 - 0.02  # nominal hover thrust no longer holds it


def test_camera_blackout_is_one_window_of_its_length(make_env):
    env = make_env("SkyGrip-Align-v0", obs_mode="rgbd", camera_blackout=1.0, **CALM)
    obs, _ = env.reset(seed=2)
    black = []
    hold = np.zeros(6, np.float32)
    hold[0] = robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
    for _ in range(env.spec.max_episode_steps):
        obs, _, terminated, truncated, _ = env.step(hold)
        black.append(bool(obs["rgb"].max() == 0 and obs["depth"].max() == 0.0))
        if terminated or truncated:
            break
    runs = np.flatnonzero(np.diff(np.r_[0, np.array(black, int), 0]))
    assert len(runs) == 2, "exactly one blackout window"
    assert runs[1] - runs[0] == 50  # 1 s at 50 Hz


def test_camera_pose_error_moves_the_view_per_episode(make_env):
    def first_frame(**kwargs):
        env = make_env("SkyGrip-Align-v0", obs_mode="rgbd", depth_noise_std=0.0, depth_missing_prob=0.0,
                       **kwargs, **CALM)
        return env.reset(seed=4)[0]["depth"]

    nominal = first_frame()
    shifted = first_frame(camera_pose_error=(0.02, 2.0))
    assert np.abs(shifted - nominal).mean() > 1e-3
    np.testing.assert_array_equal(shifted, first_frame(camera_pose_error=(0.02, 2.0)))  # seeded


def test_image_noise_has_its_std(make_env):
    env = make_env("SkyGrip-Align-v0", obs_mode="rgbd", image_noise_std=8.0, **CALM)
    obs, _ = env.reset(seed=5)  # at rest: no motion blur
    clean, _ = env.unwrapped.render_camera(noise=False)
    diff = obs["rgb"].astype(float) - clean.astype(float)
    inside = (clean > 20) & (clean < 235)  # away from clipping
    assert np.std(diff[inside]) == pytest.approx(8.0, rel=0.1)


@pytest.mark.parametrize("kwargs, name", [
    (dict(rotor_efficiency=(0.2, 1, 1, 1)), "rotor_efficiency"),
    (dict(rotor_efficiency=(1, 1)), "rotor_efficiency"),
    (dict(action_latency=0.5), "action_latency"),
    (dict(mass_scale=3.0), "mass_scale"),
    (dict(camera_blackout=-1.0), "camera_blackout"),
    (dict(camera_pose_error=(0.0, 9.0)), "camera_pose_error"),
    (dict(image_noise_std=40.0), "image_noise_std"),
])
def test_bad_fault_values_name_the_parameter(make_env, kwargs, name):
    with pytest.raises(ConfigError, match=name):
        make_env("SkyGrip-Align-v0", **kwargs)
