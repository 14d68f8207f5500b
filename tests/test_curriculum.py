"""The start-spread curriculum: the env kwarg, its setter, the training callback and the recipe key."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from skygrip_agents.learning import StartSpreadCurriculum, check_curriculum
from skygrip_env import TASK_IDS, ConfigError


def _start(env_id: str, seed: int, **kwargs):
    env = gym.make(env_id, **kwargs)
    _, info = env.reset(seed=seed)
    state = np.concatenate([env.unwrapped.data.qpos, env.unwrapped.data.qvel])
    env.close()
    return info, state


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_full_spread_is_the_task_bit_for_bit(env_id):
    for seed in (0, 1, 2):
        assert np.array_equal(_start(env_id, seed)[1], _start(env_id, seed, start_spread=1.0)[1])


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_starts_narrow_toward_the_target_as_the_spread_shrinks(env_id):
    errors = {s: [_start(env_id, seed, start_spread=s)[0]["ee_error"] for seed in range(12)]
              for s in (0.0, 0.3, 0.6, 1.0)}
    medians = [float(np.median(errors[s])) for s in sorted(errors)]
    assert all(a < b for a, b in zip(medians[:-1], medians[1:], strict=True)), medians
    if env_id == "SkyGrip-Approach-v0":  # 0.4 m in front of the disc, facing it: ~0.2 m from the target
        assert all(0.1 < e < 0.3 for e in errors[0.0]), errors[0.0]
        assert min(errors[1.0]) > 0.7
    else:  # on the standoff itself
        assert max(errors[0.0]) < 1e-9


def test_approach_at_zero_spread_starts_level_facing_the_flower():
    env = gym.make("SkyGrip-Approach-v0", start_spread=0.0)
    for seed in range(5):
        _, info = env.reset(seed=seed)
        to_target = info["target_pos"][:2] - info["uav_pos"][:2]
        w, x, y, z = info["uav_quat"]
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        bearing = math.atan2(to_target[1], to_target[0])
        assert abs(math.remainder(yaw - bearing, 2 * math.pi)) < 1e-6
        assert info["ee_clearance"] > 0.1 and not info["flower_contact"]
    env.close()


def test_set_start_spread_reaches_the_env_through_wrappers_and_vector_envs():
    from stable_baselines3.common.env_util import make_vec_env

    env = gym.make("SkyGrip-Align-v0")
    env.get_wrapper_attr("set_start_spread")(0.0)
    assert env.reset(seed=4)[1]["ee_error"] < 1e-9
    with pytest.raises(ConfigError, match="start_spread"):
        env.get_wrapper_attr("set_start_spread")(1.5)
    assert env.unwrapped.start_spread == 0.0  # a refused value changes nothing
    env.close()
    vec = make_vec_env("SkyGrip-Hover-v0", n_envs=2, seed=0)
    vec.env_method("set_start_spread", 0.0)
    assert vec.get_attr("start_spread") == [0.0, 0.0]
    vec.close()


def test_a_mission_refuses_a_start_spread():
    with pytest.raises(ConfigError, match="start_spread applies to the one-flower tasks"):
        gym.make("SkyGrip-Pollinate-v0", start_spread=0.5)
    env = gym.make("SkyGrip-Pollinate-v0")
    with pytest.raises(ConfigError, match="start_spread"):
        env.get_wrapper_attr("set_start_spread")(0.5)
    env.close()


@pytest.mark.parametrize(("value", "message"), [
    ("yes", "curriculum='yes' must be true or a mapping"),
    ({"start": 1.5}, r"curriculum.start=1.5 must be a number in 0-1"),
    ({"step": 0}, r"curriculum.step=0 must be a number in \(0, 1\]"),
    ({"episodes": 2.5}, r"curriculum.episodes=2.5 must be an integer >= 1"),
    ({"success": True}, r"curriculum.success=True must be"),
    ({"widen": 0.1}, r"unknown key 'widen'"),
])
def test_bad_curriculum_settings_say_what_is_allowed(value, message):
    with pytest.raises(ConfigError, match=message):
        check_curriculum(value)


def test_curriculum_defaults():
    assert check_curriculum(None) is None and check_curriculum(False) is None
    assert check_curriculum(True) == {"start": 0.2, "step": 0.2, "success": 0.8, "episodes": 50}
    assert check_curriculum({"start": 0, "episodes": 5})["start"] == 0.0


def _driven_callback(tmp_path: Path, **settings):
    """A curriculum callback on a 2-env vector env, driven step by step with made-up outcomes."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import Logger

    vec = make_vec_env("SkyGrip-Hover-v0", n_envs=2, seed=0)
    model = PPO("MlpPolicy", vec, n_steps=8, batch_size=8, device="cpu")
    model.set_logger(Logger(folder=None, output_formats=[]))
    callback = StartSpreadCurriculum(path=tmp_path / "curriculum.yml", **settings)
    callback.init_callback(model)
    callback.on_training_start({}, {})

    def step(dones, successes):
        callback.update_locals({"dones": np.array(dones), "infos": [{"is_success": s} for s in successes]})
        callback.on_step()

    return vec, callback, step


def test_the_spread_widens_when_enough_episodes_begun_at_it_succeed(tmp_path):
    vec, callback, step = _driven_callback(tmp_path, start=0.2, step=0.3, success=0.75, episodes=4)
    assert vec.get_attr("start_spread") == [0.2, 0.2]
    step([True, True], [True, False])
    step([True, False], [True, False])
    assert callback.spread == 0.2  # 3 episodes so far
    step([False, True], [False, True])  # the 4th: 3 of 4 = 0.75 >= 0.75
    assert callback.spread == 0.5 and vec.get_attr("start_spread") == [0.5, 0.5]
    step([True, True], [True, True])  # both began at 0.2 (reset before the change): not counted
    step([True, True], [False, False])  # began at 0.5: 2 failures
    step([True, True], [True, True])  # 2 of 4: stays, and the window starts again
    assert callback.spread == 0.5
    step([True, True], [True, True])
    step([True, True], [True, True])  # 4 of 4
    assert callback.spread == 0.8
    saved = yaml.safe_load((tmp_path / "curriculum.yml").read_text())
    assert saved["start_spread"] == 0.8
    assert [h["start_spread"] for h in saved["history"]] == [0.2, 0.5, 0.8]
    assert [h.get("success_rate") for h in saved["history"]] == [None, 0.75, 1.0]
    vec.close()


def test_episodes_begun_before_a_change_are_not_counted(tmp_path):
    vec, callback, step = _driven_callback(tmp_path, start=0.0, step=0.5, success=1.0, episodes=2)
    step([True, False], [True, False])
    step([True, False], [True, False])  # env 0 twice at 0.0: widens to 0.5
    assert callback.spread == 0.5
    step([False, True], [False, True])  # env 1's episode began at 0.0: not counted
    step([True, False], [True, False])  # env 0's began at 0.0 too (it reset before the change)
    assert callback.spread == 0.5
    step([False, True], [False, True])  # env 1's next one began at 0.5: counted
    assert callback.spread == 0.5
    step([True, False], [True, False])  # and env 0's: 2 of 2
    assert callback.spread == 1.0
    for _ in range(3):  # full spread: nothing further
        step([True, True], [True, True])
    assert callback.spread == 1.0
    vec.close()


def test_a_resumed_curriculum_carries_on_from_its_file(tmp_path):
    vec, callback, step = _driven_callback(tmp_path, start=0.1, step=0.4, success=0.5, episodes=2)
    step([True, True], [True, True])
    assert callback.spread == 0.5
    vec.close()
    vec, resumed, _ = _driven_callback(tmp_path, start=0.1, step=0.4, success=0.5, episodes=2)
    assert resumed.spread == 0.5 and vec.get_attr("start_spread") == [0.5, 0.5]
    assert [h["start_spread"] for h in resumed.history] == [0.1, 0.5]
    vec.close()


@pytest.mark.slow
def test_a_recipe_with_a_curriculum_trains_and_widens(tmp_path):
    """train() with a recipe's curriculum: starts at 0, widens as Hover's 0 s holds succeed."""
    from skygrip_agents.learning import train

    recipe = tmp_path / "ppo.yml"
    recipe.write_text(yaml.safe_dump({"SkyGrip-Hover-v0": {
        "n_envs": 2, "normalize": True, "n_steps": 64, "batch_size": 64, "n_epochs": 1,
        "env_kwargs": {"hold_time": 0.0},
        "curriculum": {"start": 0.0, "step": 0.05, "success": 0.9, "episodes": 10}}}))
    run = train("ppo", "SkyGrip-Hover-v0", hyperparams=recipe, timesteps=512, eval_freq=512, eval_episodes=1,
                out=tmp_path / "runs", progress=False)
    saved = yaml.safe_load((run / "curriculum.yml").read_text())
    spreads = [h["start_spread"] for h in saved["history"]]
    assert spreads[0] == 0.0 and saved["start_spread"] == spreads[-1] > 0.0
    assert spreads == sorted(spreads)
    assert all(h["success_rate"] >= 0.9 for h in saved["history"][1:])
    with pytest.raises(ConfigError, match="sets start_spread itself"):
        train("ppo", "SkyGrip-Hover-v0", hyperparams=recipe, env_kwargs={"start_spread": 0.5},
              timesteps=64, out=tmp_path / "runs", progress=False)
