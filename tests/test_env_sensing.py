"""Sensing of every SkyGrip env: metric depth, colour images, sensor noise, render modes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skygrip_env import ENV_IDS
from skygrip_env import robot_spec as spec

WALL_X = 3.0  # m, inner faces of the wall boxes at x = +-3.0
CLEAN_DEPTH = {"depth_noise_std": 0.0, "depth_missing_prob": 0.0}
SIZE = {"image_width": 81, "image_height": 61}  # odd: a pixel sits on the optical axis


def _face_a_wall(env, place_vehicle, yaw_offset: float, arm_q=(0.0, 0.0)) -> tuple[float, int]:
    """Put the camera 0.6-0.7 m from the x-wall on the side away from flower 0.

    Returns the known distance (m) along the optical axis to the wall, and the wall side.
    """
    model, data = env.unwrapped.model, env.unwrapped.data
    flower_x = data.site("flower0_pollination").xpos[0]
    side = 1 if flower_x < 0.0 else -1  # flower stands keep |x| <= 2.4: the strip beyond is free
    yaw = (0.0 if side > 0 else math.pi) + yaw_offset
    place_vehicle(env, (side * 2.3, 0.1, 1.5), (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)), arm_q=arm_q)
    cam = model.camera("quadrotor/arm_camera").id
    position, R = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)
    axis = -R[:, 2]  # MuJoCo cameras look along their local -z
    distance = (side * WALL_X - position[0]) / axis[0]
    assert 0.3 < distance < 1.5
    return float(distance), side


@pytest.mark.parametrize(("yaw_offset", "arm_q"),
                         [(0.0, (0.0, 0.0)), (0.35, (0.0, 0.0)), (-0.2, (0.3, -0.3))])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_depth_is_metric_along_the_optical_axis(env_id, yaw_offset, arm_q, make_env, place_vehicle):
    env = make_env(env_id, obs_mode="rgbd", **CLEAN_DEPTH, **SIZE)
    env.reset(seed=0)
    distance, _ = _face_a_wall(env, place_vehicle, yaw_offset, arm_q)
    _, depth = env.unwrapped.render_camera()
    centre = depth[SIZE["image_height"] // 2, SIZE["image_width"] // 2]
    assert centre == pytest.approx(distance, abs=0.01)
    if yaw_offset == 0.0 and arm_q == (0.0, 0.0):  # wall square to the axis: one depth everywhere
        np.testing.assert_allclose(depth, distance, atol=0.01)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rgbd_observation_images(env_id, make_env):
    env = make_env(env_id, obs_mode="rgbd")
    obs, _ = env.reset(seed=0)
    rgb, depth = obs["rgb"], obs["depth"]
    assert rgb.dtype == np.uint8 and rgb.shape == (120, 160, 3)
    assert depth.dtype == np.float32 and depth.shape == (120, 160, 1)
    assert rgb.reshape(-1, 3).std(axis=0).max() > 10.0, "flat colour image"
    assert np.all((depth == 0.0) | ((depth >= spec.CAMERA_NEAR) & (depth <= spec.CAMERA_FAR)))
    assert np.mean(depth > 0.0) > 0.5


@pytest.mark.parametrize(("width", "height"), [(64, 48), (32, 96)])
def test_image_size_arguments_set_the_shapes(width, height, make_env):
    env = make_env("SkyGrip-Align-v0", obs_mode="rgbd", image_width=width, image_height=height)
    obs, _ = env.reset(seed=0)
    assert obs["rgb"].shape == (height, width, 3)
    assert obs["depth"].shape == (height, width, 1)
    assert env.observation_space["rgb"].shape == (height, width, 3)
    assert env.observation_space["depth"].shape == (height, width, 1)
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_depth_noise_and_missing_pixels(env_id, make_env, place_vehicle):
    clean = make_env(env_id, obs_mode="rgbd", **CLEAN_DEPTH, **SIZE)
    noisy = make_env(env_id, obs_mode="rgbd", depth_noise_std=0.05, depth_missing_prob=0.0, **SIZE)
    holed = make_env(env_id, obs_mode="rgbd", depth_noise_std=0.0, depth_missing_prob=0.3, **SIZE)
    depths = []
    for env in (clean, noisy, holed):
        env.reset(seed=0)
        _face_a_wall(env, place_vehicle, 0.2)
        depths.append(env.unwrapped.render_camera()[1])
    truth, with_noise, with_holes = depths
    assert np.all(truth > 0.0)
    # Noise std is depth_noise_std * z^2.
    relative = (with_noise - truth) / truth**2
    assert np.std(relative) == pytest.approx(0.05, rel=0.1)
    assert abs(np.mean(relative)) < 0.005
    # Missing pixels read 0; the others are exact.
    missing = with_holes == 0.0
    assert np.mean(missing) == pytest.approx(0.3, abs=0.03)
    np.testing.assert_array_equal(with_holes[~missing], truth[~missing])
    # And fresh noise each frame.
    assert not np.array_equal(noisy.unwrapped.render_camera()[1], with_noise)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_default_depth_noise_is_small(env_id, make_env, place_vehicle):
    """The default depth noise has the documented size: N(0, depth_noise_std z^2), a few holes."""
    env = make_env(env_id, obs_mode="rgbd")  # default noise and image size (160 x 120)
    env.reset(seed=0)
    raw = env.unwrapped
    std, missing_prob = raw.depth_noise_std, raw.depth_missing_prob
    assert 0.0 < std <= 0.005 and 0.0 < missing_prob <= 0.05  # "small": millimetres at 1 m
    _face_a_wall(env, place_vehicle, 0.2)
    truth = raw.render_camera(noise=False)[1]  # the same state, no noise (and no RNG draw)
    depth = raw.render_camera()[1]
    assert truth.shape == depth.shape == (120, 160)
    assert np.all(truth > 0.0)  # the wall fills the view, within the sensor range
    # Missing pixels: about depth_missing_prob of them read 0 (4 binomial sigmas).
    holes = depth == 0.0
    sigma = math.sqrt(missing_prob * (1.0 - missing_prob) / holes.size)
    assert abs(np.mean(holes) - missing_prob) < 4.0 * sigma + 1e-9
    assert holes.any()
    # The others are noisy: (depth - truth) / z^2 has std depth_noise_std (within 15%) and mean 0.
    error = (depth[~holes].astype(np.float64) - truth[~holes]) / truth[~holes].astype(np.float64) ** 2
    assert np.std(error) == pytest.approx(std, rel=0.15)
    assert abs(np.mean(error)) < 0.1 * std
    assert np.mean(depth[~holes] != truth[~holes]) > 0.99  # every valid pixel gets its own draw
    # In metres, at this 0.6-0.7 m range: under 2 mm.
    assert np.std(depth[~holes].astype(np.float64) - truth[~holes]) < 0.002


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_state_noise_perturbs_observation_not_info(env_id, make_env):
    exact, noisy = make_env(env_id), make_env(env_id, state_noise_std=0.01)
    obs_exact, info_exact = exact.reset(seed=0)
    obs_noisy, info_noisy = noisy.reset(seed=0)
    assert not np.allclose(obs_exact[0:3], obs_noisy[0:3], atol=1e-4)
    assert np.abs(obs_exact[0:3] - obs_noisy[0:3]).max() < 0.1
    np.testing.assert_array_equal(info_exact["uav_pos"], info_noisy["uav_pos"])
    assert noisy.observation_space.contains(obs_noisy)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_rgb_array(env_id, make_env):
    env = make_env(env_id, render_mode="rgb_array", render_width=96, render_height=64)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (64, 96, 3)
    assert frame.reshape(-1, 3).std(axis=0).max() > 10.0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_depth_array_is_metric(env_id, make_env, place_vehicle):
    env = make_env(env_id, render_mode="depth_array", render_width=96, render_height=64)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5))
    frame = env.render()
    assert frame.shape == (64, 96) and np.issubdtype(frame.dtype, np.floating)
    assert np.all(np.isfinite(frame)) and frame.min() > 0.0
    # The chase camera sits ~1.6 m from the vehicle it tracks: metres, not a [0, 1] z-buffer.
    vehicle = frame[24:40, 40:56]
    assert 0.8 < vehicle.min() < 2.5
    assert np.median(frame) > 1.0


@pytest.mark.parametrize("obs_mode", ["state", "rgbd"])
@pytest.mark.parametrize("render_mode", ["rgb_array", "depth_array"])
def test_render_does_not_disturb_observations(render_mode, obs_mode, make_env, hover_action):
    plain = make_env("SkyGrip-Align-v0", obs_mode=obs_mode)
    rendered = make_env("SkyGrip-Align-v0", obs_mode=obs_mode, render_mode=render_mode)
    for env in (plain, rendered):
        env.reset(seed=1)
    for _ in range(3):
        a = plain.step(hover_action)[0]
        rendered.render()
        b = rendered.step(hover_action)[0]
        for x, y in zip(*(list(o.values()) if isinstance(o, dict) else [o] for o in (a, b)), strict=True):
            np.testing.assert_array_equal(x, y)
