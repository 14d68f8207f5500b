"""stable-baselines3 on the batched env: SB3VectorEnv steps exactly as SB3's DummyVecEnv over
single envs (observations, rewards, dones, terminal observations, TimeLimit.truncated, infos),
with the recipe's observation transforms batched (VectorHeadingFrame, VectorFineFeatures)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

pytest.importorskip("stable_baselines3")
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

from skygrip_agents.learning import SB3VectorEnv, make_training_env  # noqa: E402
from skygrip_env import ConfigError, robot_spec, wrap_observations, wrap_vector_observations  # noqa: E402

N, SEED = 4, 100_000


def _same(a, b, where: str) -> None:
    if isinstance(b, dict):
        assert set(a) == set(b), (where, set(a) ^ set(b))
        for key in b:
            _same(a[key], b[key], f"{where}/{key}")
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert a.dtype == b.dtype and a.shape == b.shape, (where, a.dtype, b.dtype)
        assert np.array_equal(a, b), where


def pair(env_id: str, kwargs: dict, frame: str = "world", fine: bool = False):
    ours = make_training_env(env_id, N, SEED, kwargs, obs_frame=frame, fine_features=fine, threads=1)
    theirs = make_vec_env(env_id, n_envs=N, seed=SEED, env_kwargs=kwargs, vec_env_cls=DummyVecEnv,
                          wrapper_class=wrap_observations, wrapper_kwargs={"obs_frame": frame, "fine_features": fine})
    return ours, theirs


@pytest.mark.parametrize(("env_id", "kwargs", "frame", "fine"), [
    ("SkyGrip-Align-v0", {}, "heading", False),
    ("SkyGrip-Approach-v0", {"terminate_on_success": False, "closing_reward": 20.0}, "heading", True),
    ("SkyGrip-Hover-v0", {"obs_mode": "goal"}, "world", False),
    ("SkyGrip-Pollinate-v0", {}, "world", False),
    ("SkyGrip-Align-v0", {"randomize_faults": True}, "heading", False),  # a nested reset info ("faults")
])
def test_steps_as_dummy_vec_env(env_id, kwargs, frame, fine):
    ours, theirs = pair(env_id, kwargs, frame, fine)
    assert ours.observation_space == theirs.observation_space
    _same(ours.reset(), theirs.reset(), "reset")
    rng, ends, truncations = np.random.default_rng(3), 0, 0
    for t in range(450):
        actions = rng.uniform(-1.0, 1.0, (N, 6)).astype(np.float32)
        if t % 150 < 120:  # mostly near hover: long episodes, some to the time limit
            actions *= 0.05
            actions[:, 0] += robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
        obs, rewards, dones, infos = ours.step(actions)
        obs2, rewards2, dones2, infos2 = theirs.step(actions)
        _same(obs, obs2, f"step {t} obs")
        _same(rewards, rewards2, f"step {t} rewards")
        _same(dones, dones2, f"step {t} dones")
        for i in range(N):
            assert set(infos[i]) == set(infos2[i]), (t, i, set(infos[i]) ^ set(infos2[i]))
            for key, value in infos2[i].items():
                if key == "episode":  # Monitor per env against VecMonitor: the return summed in float32
                    assert infos[i][key]["l"] == value["l"]
                    assert infos[i][key]["r"] == pytest.approx(value["r"], rel=1e-5, abs=1e-4)
                else:
                    _same(infos[i][key], value, f"step {t} env {i} info {key}")
        for i in np.flatnonzero(dones):  # the next episode's reset info, as DummyVecEnv keeps it
            _same(ours.unwrapped.reset_infos[i], theirs.reset_infos[i], f"step {t} env {i} reset info")
        ends += int(dones.sum())
        truncations += sum(bool(info.get("TimeLimit.truncated")) for info in infos)
    assert ends > 0
    ours.close()
    theirs.close()


def test_env_method_get_set_attr_and_her_compute_reward():
    venv = make_training_env("SkyGrip-Align-v0", 2, SEED, {"obs_mode": "goal"}, threads=1)
    venv.reset()
    assert venv.get_attr("obs_mode") == ["goal", "goal"]
    venv.env_method("set_start_spread", 0.3)
    assert venv.get_attr("start_spread", indices=[1]) == [0.3]
    venv.set_attr("success_threshold", 0.04, indices=0)
    assert venv.get_attr("success_threshold") == [0.04, 0.05]
    goals = np.zeros((3, 3), np.float32)
    far = goals + 1.0
    rewards = venv.env_method("compute_reward", goals, far, [{}] * 3, indices=[0])[0]
    assert rewards.shape == (3,)
    assert venv.env_is_wrapped(gym.Wrapper) == [False, False]
    venv.close()


def test_vec_normalize_save_and_load(tmp_path):
    venv = VecNormalize(make_training_env("SkyGrip-Hover-v0", 2, SEED, threads=1))
    venv.reset()
    for _ in range(20):
        venv.step(np.zeros((2, 6), np.float32))
    venv.save(str(tmp_path / "norm.pkl"))
    loaded = VecNormalize.load(str(tmp_path / "norm.pkl"), make_training_env("SkyGrip-Hover-v0", 2, SEED, threads=1))
    assert np.array_equal(loaded.obs_rms.mean, venv.obs_rms.mean)


def test_needs_same_step_autoreset_and_vector_envs():
    with pytest.raises(ConfigError, match="SAME_STEP"):
        SB3VectorEnv(gym.make_vec("SkyGrip-Hover-v0", num_envs=2))
    with pytest.raises(ConfigError, match="VectorEnv"):
        wrap_vector_observations(gym.make("SkyGrip-Hover-v0"), "heading")


def test_vector_frames_transform_the_final_observation():
    """NEXT_STEP / SAME_STEP wrappers: the heading frame of every observation, final ones too."""
    ours = wrap_vector_observations(gym.make_vec("SkyGrip-Hover-v0", num_envs=2, autoreset_mode=AutoresetMode.SAME_STEP,
                                                 max_episode_steps=30), "heading")
    theirs = gym.vector.SyncVectorEnv(
        [lambda: wrap_observations(gym.make("SkyGrip-Hover-v0", max_episode_steps=30), "heading")] * 2,
        autoreset_mode=AutoresetMode.SAME_STEP)
    o1, _ = ours.reset(seed=SEED)
    o2, _ = theirs.reset(seed=SEED)
    _same(o1, o2, "reset")
    hover = np.zeros((2, 6))
    hover[:, 0] = robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
    ended = 0
    for t in range(65):
        r1, r2 = ours.step(hover), theirs.step(hover)
        _same(r1[0], r2[0], f"step {t}")
        done = r1[2] | r1[3]
        assert np.array_equal(done, r2[2] | r2[3])
        for i in np.flatnonzero(done):
            _same(r1[4]["final_obs"][i], r2[4]["final_obs"][i], "final_obs")
            ended += 1
    assert ended >= 2
