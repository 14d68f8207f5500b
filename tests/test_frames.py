"""Heading-frame observations: yaw invariance, unchanged fields, the wrapper and SB3Agent's use of it."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import yaml

from skygrip_env import (
    ConfigError,
    HeadingFrame,
    check_obs_frame,
    heading_frame_obs,
    quat_to_mat,
    state_layout,
    to_heading_frame,
    yaw_of_quat,
    yaw_quat,
)

ROTATED = ("uav_quat", "uav_vel", "target_rel", "target_normal")


def _quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def _yawed(state: np.ndarray, obs_mode: str, angle: float) -> np.ndarray:
    """The same situation turned by ``angle`` about world z (directions and attitude only)."""
    layout = state_layout(obs_mode)
    out = state.astype(np.float64).copy()
    out[layout.uav_quat] = _quat_mul(yaw_quat(angle), out[layout.uav_quat])
    c, s = math.cos(angle), math.sin(angle)
    for name in ("uav_vel", "target_rel", "target_normal"):
        field = getattr(layout, name)
        if field is not None:
            x, y = out[field][0], out[field][1]
            out[field.start], out[field.start + 1] = c * x - s * y, s * x + c * y
    return out.astype(np.float32)


def _tilted_state(seed: int, obs_mode: str = "state") -> np.ndarray:
    env = gym.make("SkyGrip-Align-v0", obs_mode=obs_mode)
    obs, _ = env.reset(seed=seed)
    for _ in range(15):  # pitch and roll a little so the attitude is not pure yaw
        obs, *_ = env.step(np.array([0.1, 0.3, -0.2, 0.1, 0.2, -0.1], dtype=np.float32))
    env.close()
    return obs if obs_mode == "state" else obs["observation"]


@pytest.mark.parametrize("angle", [0.7, -2.0, 3.1])
def test_heading_frame_is_invariant_to_the_heading(angle):
    state = _tilted_state(4)
    a = to_heading_frame(state, "state")
    b = to_heading_frame(_yawed(state, "state", angle), "state")
    layout = state_layout("state")
    for name in ROTATED:
        field = getattr(layout, name)
        np.testing.assert_allclose(a[field], b[field], atol=2e-6, err_msg=name)
    # Without the transform the two differ in those fields (the test can fail).
    turned = _yawed(state, "state", angle)
    assert not np.allclose(state[layout.target_rel], turned[layout.target_rel], atol=1e-3)


def test_heading_frame_keeps_tilt_lengths_and_the_other_fields():
    state = _tilted_state(9)
    layout = state_layout("state")
    out = to_heading_frame(state, "state")
    assert out.dtype == np.float32 and out.shape == state.shape
    assert abs(yaw_of_quat(out[layout.uav_quat])) < 1e-6
    # The tilt (body z axis's angle to world z) is the same.
    tilt = quat_to_mat(state[layout.uav_quat])[2, 2]
    assert quat_to_mat(out[layout.uav_quat])[2, 2] == pytest.approx(tilt, abs=1e-6)
    for name in ("uav_vel", "target_rel", "target_normal"):
        s = getattr(layout, name)
        assert np.linalg.norm(out[s]) == pytest.approx(np.linalg.norm(state[s]), rel=1e-5)
        assert out[s][2] == pytest.approx(state[s][2], abs=1e-6)  # z stays up
    for name in ("uav_pos", "uav_rate", "arm_q", "arm_qvel", "ee_pos", "prev_action"):
        s = getattr(layout, name)
        np.testing.assert_array_equal(out[s], state[s])
    # The flower faces the vehicle: in the heading frame its normal points back along -x.
    assert out[layout.target_normal][0] < -0.95


def test_wrapper_matches_the_function_in_every_obs_mode():
    for obs_mode, key in (("state", None), ("goal", "observation"), ("rgbd", "state")):
        kwargs = dict(obs_mode=obs_mode, image_width=32, image_height=24) if obs_mode == "rgbd" \
            else dict(obs_mode=obs_mode)
        env = HeadingFrame(gym.make("SkyGrip-Align-v0", **kwargs))
        raw = gym.make("SkyGrip-Align-v0", **kwargs)
        obs, _ = env.reset(seed=2)
        ref, _ = raw.reset(seed=2)
        want = heading_frame_obs(ref, obs_mode)
        if key is None:
            np.testing.assert_array_equal(obs, want)
        else:
            np.testing.assert_array_equal(obs[key], want[key])
            others = [k for k in ref if k != key]
            for k in others:
                np.testing.assert_array_equal(obs[k], ref[k])
        assert env.observation_space.contains(obs)
        env.close()
        raw.close()


def test_bad_frame_and_bad_vector_are_named():
    with pytest.raises(ConfigError, match="obs_frame='body'"):
        check_obs_frame("body")
    with pytest.raises(ConfigError, match="not a 'state' state vector"):
        to_heading_frame(np.zeros(5), "state")
    with pytest.raises(ConfigError, match="SkyGrip"):
        HeadingFrame(gym.make("CartPole-v1"))


def test_sb3_agent_applies_the_runs_heading_frame(tmp_path):
    from stable_baselines3 import PPO

    from skygrip_agents.learning import SB3Agent

    env = HeadingFrame(gym.make("SkyGrip-Align-v0"))
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu")
    model.save(tmp_path / "model")
    obs, _ = gym.make("SkyGrip-Align-v0").reset(seed=1)  # the plain env's observation

    (tmp_path / "config.yml").write_text(yaml.safe_dump({"obs_frame": "heading"}))
    agent = SB3Agent(f"ppo:{tmp_path / 'model.zip'}")
    assert agent.obs_frame == "heading"
    want, _ = model.predict(to_heading_frame(obs, "state"), deterministic=True)
    np.testing.assert_array_equal(agent.act(obs), want)

    (tmp_path / "config.yml").write_text(yaml.safe_dump({"obs_frame": "world"}))
    plain = SB3Agent(f"ppo:{tmp_path / 'model.zip'}")
    want, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(plain.act(obs), want)

    (tmp_path / "config.yml").write_text(yaml.safe_dump({"obs_frame": "sideways"}))
    with pytest.raises(ConfigError, match="obs_frame='sideways'"):
        SB3Agent(f"ppo:{tmp_path / 'model.zip'}")


def test_fine_features_squash_target_and_velocity():
    from skygrip_env import FINE_FEATURES, FineFeatures, fine_features

    env = gym.make("SkyGrip-Approach-v0")
    obs, _ = env.reset(seed=3)
    layout = state_layout("state")
    out = fine_features(obs)
    assert out.dtype == np.float32 and out.shape == (layout.size + 6,)
    np.testing.assert_array_equal(out[:layout.size], obs)
    assert dict(FINE_FEATURES) == {"target_rel": 0.1, "uav_vel": 0.2}
    n = layout.size
    np.testing.assert_allclose(out[n:n + 3], np.tanh(obs[layout.target_rel] / 0.1), rtol=1e-6)
    np.testing.assert_allclose(out[n + 3:], np.tanh(obs[layout.uav_vel] / 0.2), rtol=1e-6, atol=1e-7)
    # A 1 cm error reads as ~0.1 in the fine copy (slope 10 at zero), saturating far away.
    state = np.zeros(layout.size, np.float32)
    state[layout.target_rel] = (0.01, -3.0, 0.0)
    assert fine_features(state)[layout.size:layout.size + 3] == pytest.approx([0.0997, -1.0, 0.0], abs=1e-4)
    # Batches keep their leading axis.
    assert fine_features(np.stack([obs, obs])).shape == (2, layout.size + 6)

    wrapped = FineFeatures(HeadingFrame(gym.make("SkyGrip-Approach-v0")))
    assert wrapped.observation_space.shape == (layout.size + 6,)
    wobs, _ = wrapped.reset(seed=3)
    assert wrapped.observation_space.contains(wobs)
    np.testing.assert_array_equal(wobs, fine_features(to_heading_frame(obs, "state")))
    wobs, *_ = wrapped.step(wrapped.action_space.sample())
    assert wrapped.observation_space.contains(wobs)
    with pytest.raises(ConfigError, match="obs_mode='state'"):
        FineFeatures(gym.make("SkyGrip-Approach-v0", obs_mode="goal"))
    with pytest.raises(ConfigError, match="size"):
        fine_features(np.zeros(5))


def test_sb3_agent_applies_the_runs_fine_features(tmp_path):
    from stable_baselines3 import PPO

    from skygrip_agents.learning import SB3Agent
    from skygrip_env import fine_features, wrap_observations

    env = wrap_observations(gym.make("SkyGrip-Approach-v0"), obs_frame="heading", fine_features=True)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu")
    model.save(tmp_path / "model")
    obs, _ = gym.make("SkyGrip-Approach-v0").reset(seed=1)
    (tmp_path / "config.yml").write_text(yaml.safe_dump({"obs_frame": "heading", "fine_features": True}))
    agent = SB3Agent(f"ppo:{tmp_path / 'model.zip'}")
    assert agent.fine_features
    want, _ = model.predict(fine_features(to_heading_frame(obs, "state")), deterministic=True)
    np.testing.assert_array_equal(agent.act(obs), want)
