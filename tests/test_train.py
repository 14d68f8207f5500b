"""train.py trains, saves a run folder, and evaluate.py scores the saved model."""

from __future__ import annotations

import math
import runpy
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from skygrip_agents import evaluate
from skygrip_agents.learning import SB3Agent, load_hyperparams, parse_policy_kwargs, parse_schedule, train
from skygrip_env import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_hyperparams_merge_default_and_env_section():
    params = load_hyperparams("ppo", "SkyGrip-Hover-v0")
    assert params["total_timesteps"] == 600_000  # env override
    assert params["learning_rate"] == "lin_5e-4"  # a schedule, parsed when the model is built
    assert params["env_kwargs"] == {"terminate_on_success": False}  # the recipe's env arguments
    assert params["n_steps"] == 64  # from default
    assert params["eval_freq"] == 100_000  # a run key from default
    assert parse_policy_kwargs("dict(net_arch=dict(pi=[8], vf=[8]), log_std_init=-1.0)") == {
        "net_arch": {"pi": [8], "vf": [8]}, "log_std_init": -1.0}


def test_linear_schedules_fall_to_zero_and_bad_ones_name_the_key():
    schedule = parse_schedule("learning_rate", "lin_5e-4")
    assert [schedule(p) for p in (1.0, 0.5, 0.0)] == [5e-4, 2.5e-4, 0.0]  # SB3's progress remaining
    assert parse_schedule("clip_range", 0.2) == 0.2 and parse_schedule("policy", "lin_1") == "lin_1"
    for bad in ("lin_", "lin_x", "lin_-1", "cos_3e-4", "3e-4"):
        with pytest.raises(ConfigError, match=r"learning_rate=.*lin_X"):
            parse_schedule("learning_rate", bad)


def test_a_bad_schedule_in_a_recipe_fails_before_training(tmp_path):
    hp = tmp_path / "ppo.yml"
    hp.write_text(yaml.safe_dump({"default": {"n_envs": 2, "n_steps": 16, "batch_size": 16,
                                              "learning_rate": "lin_fast"}}))
    with pytest.raises(ConfigError, match="learning_rate='lin_fast'"):
        train("ppo", ENV, hyperparams=hp, timesteps=64, out=tmp_path / "runs", progress=False)
    assert not (tmp_path / "runs").exists()  # refused before a run folder was made


ENV = "SkyGrip-Hover-v0"
TINY = ["--algo", "ppo", "--env", ENV, "--timesteps", "512", "--n-envs", "2", "--eval-freq", "256",
        "--eval-episodes", "1"]
TINY_KWARGS = dict(timesteps=512, n_envs=2, eval_freq=256, eval_episodes=1)


def _train_cli():
    """train.py's ``main`` (the script run as a module that is not ``__main__``)."""
    return runpy.run_path(str(ROOT / "train.py"), run_name="train_cli")["main"]


def _score(agent: str) -> dict:
    return evaluate(ENV, agent, episodes=1, seed=0).summary()
# The summary JSON contract of evaluate.py (see tests/test_evaluate.py and the README).
SUMMARY_KEYS = {"env", "agent", "episodes", "seed", "success_rate", "success_ci95", "ee_error_final_median_m",
                "ee_error_final_p90_m", "time_to_success_median_s", "flower_contact_rate", "crash_rate",
                "sim_seconds", "wall_seconds", "per_episode"}
EPISODE_KEYS = {"seed", "success", "ee_error_final_m", "time_to_success_s", "termination_reason",
                "flower_contact", "crash", "sim_seconds"}


def _parameters(path):
    from stable_baselines3 import PPO

    return {k: v.clone() for k, v in PPO.load(path, device="cpu").policy.state_dict().items()}


def _same_parameters(a, b) -> bool:
    import torch

    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _load_pickle(path):
    import pickle

    with open(path, "rb") as f:
        return pickle.load(f)


@pytest.mark.slow
def test_ppo_run_folder_and_evaluation(tmp_path):
    """A tiny PPO budget runs end to end; evaluate.py scores the saved model; a seed repeats a run."""
    from stable_baselines3 import PPO

    run = _train_cli()([*TINY, "--seed", "3", "--out", str(tmp_path)])  # the command line
    assert run == tmp_path / "ppo" / f"{ENV}_1"
    for name in ("model.zip", "best_model.zip", "evaluations.npz", "vecnormalize.pkl",
                 "vecnormalize_final.pkl", "config.yml", "args.yml"):
        assert (run / name).is_file(), name
    # config.yml: the shipped hyperparameters (default + env section) with the command line's overrides.
    expected = load_hyperparams("ppo", ENV)
    expected.update(total_timesteps=512, n_envs=2)
    assert yaml.safe_load((run / "config.yml").read_text()) == expected
    args = yaml.safe_load((run / "args.yml").read_text())
    assert (args["algo"], args["env"], args["seed"]) == ("ppo", ENV, 3)
    assert (args["timesteps"], args["n_envs"]) == (512, 2)
    # evaluations.npz: one evaluation every 256 env steps, one episode each.
    evaluations = np.load(run / "evaluations.npz")
    np.testing.assert_array_equal(evaluations["timesteps"], [256, 512])
    assert evaluations["results"].shape == (2, 1) and np.all(evaluations["ep_lengths"] >= 1)
    # The saved models load, were trained for the whole budget and act in the env's spaces.
    env = gym.make(ENV)
    final = PPO.load(run / "model.zip", device="cpu")
    assert final.num_timesteps == 512
    assert final.lr_schedule(1.0) == pytest.approx(5e-4) and final.lr_schedule(0.5) == pytest.approx(2.5e-4)
    assert final.observation_space == env.observation_space and final.action_space == env.action_space
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(final.predict(obs, deterministic=True)[0].astype(np.float32))
    env.close()
    # Normalization statistics: from the training env (512 steps of it), each paired with its model.
    stats = _load_pickle(run / "vecnormalize_final.pkl")
    assert stats.obs_rms.mean.shape == final.observation_space.shape and stats.obs_rms.count >= 512
    agent = SB3Agent(str(run / "model.zip"))  # algorithm read from args.yml
    assert type(agent.model).__name__ == "PPO"
    np.testing.assert_array_equal(agent._normalize.obs_rms.mean, stats.obs_rms.mean)
    best_stats = _load_pickle(run / "vecnormalize.pkl")
    np.testing.assert_array_equal(SB3Agent(str(run / "best_model.zip"))._normalize.obs_rms.mean,
                                  best_stats.obs_rms.mean)
    # evaluate.py scores the saved model with the documented summary.
    summary = _score(f"sb3:{run / 'best_model.zip'}")
    assert SUMMARY_KEYS <= summary.keys()
    assert summary["env"] == ENV and summary["episodes"] == 1 and summary["seed"] == 0
    (episode,) = summary["per_episode"]
    assert EPISODE_KEYS <= episode.keys() and episode["seed"] == 0
    assert summary["success_rate"] == float(episode["success"])
    lo, hi = summary["success_ci95"]
    assert 0.0 <= lo <= summary["success_rate"] <= hi <= 1.0
    assert summary["sim_seconds"] == pytest.approx(episode["sim_seconds"]) and episode["sim_seconds"] > 0.0
    assert math.isfinite(episode["ee_error_final_m"])

    # Seeded: the same command again (next run folder) trains the same weights and scores the same;
    # another seed trains other weights.
    again = train("ppo", ENV, seed=3, out=tmp_path, **TINY_KWARGS)  # the library
    assert again == tmp_path / "ppo" / f"{ENV}_2"
    assert _same_parameters(_parameters(run / "model.zip"), _parameters(again / "model.zip"))
    assert _same_parameters(_parameters(run / "best_model.zip"), _parameters(again / "best_model.zip"))
    np.testing.assert_array_equal(np.load(again / "evaluations.npz")["results"], evaluations["results"])
    np.testing.assert_array_equal(_load_pickle(again / "vecnormalize_final.pkl").obs_rms.mean,
                                  stats.obs_rms.mean)
    repeat = _score(f"sb3:{again / 'best_model.zip'}")
    assert repeat["per_episode"][0]["ee_error_final_m"] == episode["ee_error_final_m"]
    other = train("ppo", ENV, seed=4, out=tmp_path, **TINY_KWARGS)
    assert not _same_parameters(_parameters(run / "model.zip"), _parameters(other / "model.zip"))


@pytest.mark.slow
def test_sac_her_on_goal_observations(tmp_path):
    hp = tmp_path / "sac.yml"
    tiny = {"policy": "MultiInputPolicy", "n_envs": 1, "total_timesteps": 300,
            "learning_starts": 100, "buffer_size": 2000, "batch_size": 32}
    hp.write_text(yaml.safe_dump({"default": tiny}))
    run = train("sac", "SkyGrip-Align-v0", her=True, env_kwargs={"obs_mode": "goal"}, hyperparams=hp,
                eval_freq=1000, out=tmp_path)
    assert (run / "model.zip").is_file() and not (run / "vecnormalize.pkl").exists()
    # It plays on goal observations through evaluate.py's loader (HER's replay buffer, which would
    # need the training env, is not rebuilt for playing).
    from skygrip_agents import evaluate

    played = evaluate("SkyGrip-Align-v0", agent=f"sb3:sac:{run / 'model.zip'}", episodes=1, seed=7000,
                      env_kwargs={"obs_mode": "goal"})
    assert played.results[0]["sim_seconds"] > 0.0


@pytest.mark.slow
def test_td3_has_hyperparameters(tmp_path):
    run = train("td3", "SkyGrip-Hover-v0", timesteps=200, eval_freq=1000, out=tmp_path)
    assert yaml.safe_load((run / "config.yml").read_text())["learning_rate"] == 1.0e-3
    assert (run / "model.zip").is_file()


def test_her_requires_goal_observations(tmp_path):
    with pytest.raises(ConfigError, match="obs_mode=goal"):
        train("sac", her=True, out=tmp_path)
    with pytest.raises(SystemExit, match="^error: .*obs_mode=goal"):
        _train_cli()(["--algo", "sac", "--her", "--out", str(tmp_path)])
    assert not list(tmp_path.iterdir())  # no run folder for a run that cannot start


def test_evaluation_seeds_stay_below_the_report_seeds(tmp_path):
    with pytest.raises(ConfigError, match="report seeds"):
        train("ppo", ENV, seed=190_000, out=tmp_path)
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
@pytest.mark.parametrize("args, message", [
    (["--env-kwargs", "obs_mode"], "'obs_mode' is not key=value"),
    (["--env-kwargs", "colour=red"], "unknown parameter 'colour'"),
    (["--recipe", "ppo_fast"], "no packaged recipe of that name; packaged: ppo, ppo_curriculum"),
    (["--recipe", "ppo_curriculum", "--hyperparams", "x.yml"], "not both"),
])
def test_cli_errors_are_one_line(tmp_path, args, message):
    cmd = [sys.executable, str(ROOT / "train.py"), "--env", ENV, "--out", str(tmp_path), *args]
    result = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 1, result.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], result.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_resume_continues_from_the_newest_checkpoint(tmp_path):
    """A run stopped early resumes in its own folder from its checkpoint, and can be extended."""
    run = train("ppo", ENV, seed=1, out=tmp_path, checkpoint_freq=256, progress=False, **TINY_KWARGS)
    checkpoints = sorted((run / "checkpoints").glob("rl_model_*_steps.zip"))
    assert checkpoints and (run / "checkpoints" / "rl_model_vecnormalize_512_steps.pkl").is_file()
    timing = yaml.safe_load((run / "timing.yml").read_text())
    assert timing["env_steps"] == 512 and timing["env_steps_per_second"] > 0
    assert (run / "tb").is_dir()  # TensorBoard logs
    resumed = train("ppo", ENV, resume=run, timesteps=1024, progress=False, eval_freq=256, eval_episodes=1)
    assert resumed == run
    from stable_baselines3 import PPO

    assert PPO.load(run / "model.zip", device="cpu").num_timesteps == 1024
    timing = yaml.safe_load((run / "timing.yml").read_text())
    assert timing["resumed_from_steps"] == 512 and timing["env_steps"] == 512
    # The record carries on: the first run's evaluations stay in evaluations.npz.
    np.testing.assert_array_equal(np.load(run / "evaluations.npz")["timesteps"], [256, 512, 768, 1024])
    assert yaml.safe_load((run / "config.yml").read_text())["total_timesteps"] == 1024
    with pytest.raises(ConfigError, match="resume"):
        train("ppo", ENV, resume=tmp_path / "nothing-here", progress=False)


@pytest.mark.slow
def test_tqc_from_sb3_contrib_trains(tmp_path):
    recipe = tmp_path / "tqc.yml"
    recipe.write_text(yaml.safe_dump({"default": {"policy": "MlpPolicy", "total_timesteps": 300,
                                                  "learning_starts": 100, "batch_size": 32,
                                                  "policy_kwargs": "dict(net_arch=[32, 32], n_critics=2)"}}))
    run = train("tqc", ENV, seed=0, out=tmp_path, hyperparams=recipe, eval_freq=300, eval_episodes=1,
                progress=False)
    agent = SB3Agent(str(run / "model.zip"))
    assert type(agent.model).__name__ == "TQC" and agent.model.num_timesteps == 300


def test_fine_features_recipe_trains_and_scores(tmp_path):
    """``fine_features: true`` in a recipe: the model reads the longer observation, the run
    records it, torch's thread count comes back, and evaluate.py scores it on the plain env."""
    import torch

    from skygrip_env import state_layout

    recipe = tmp_path / "ppo.yml"
    recipe.write_text(yaml.safe_dump({"default": {"policy": "MlpPolicy", "n_steps": 64, "batch_size": 64,
                                                  "normalize": True, "obs_frame": "heading",
                                                  "fine_features": True}}))
    threads = torch.get_num_threads()
    run = train("ppo", ENV, seed=0, out=tmp_path, hyperparams=recipe, progress=False, **TINY_KWARGS)
    assert torch.get_num_threads() == threads
    assert yaml.safe_load((run / "config.yml").read_text())["fine_features"] is True
    agent = SB3Agent(str(run / "model.zip"))
    assert agent.fine_features and agent.model.observation_space.shape == (state_layout("state").size + 6,)
    summary = _score(f"sb3:{run / 'model.zip'}")
    assert summary["episodes"] == 1 and math.isfinite(summary["per_episode"][0]["ee_error_final_m"])
    recipe.write_text(yaml.safe_dump({"default": {"fine_features": "yes"}}))
    with pytest.raises(ConfigError, match="fine_features='yes'"):
        train("ppo", ENV, out=tmp_path / "bad", hyperparams=recipe, progress=False, **TINY_KWARGS)
    recipe.write_text(yaml.safe_dump({"default": {"fine_features": True}}))
    with pytest.raises(ConfigError, match="obs_mode='state'"):
        train("ppo", ENV, out=tmp_path / "bad", hyperparams=recipe, env_kwargs={"obs_mode": "goal"},
              progress=False, **TINY_KWARGS)


def test_frame_stack_recipe_trains_and_the_agent_stacks_as_training_did(tmp_path):
    """``frame_stack: 3``: the model reads three normalized observations; SB3Agent, fed the raw
    env's observations one at a time, gives the actions of the model on SB3's own
    VecFrameStack(VecNormalize(env)) of the same steps, and forgets its frames on reset."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize

    from skygrip_env import state_layout

    recipe = tmp_path / "ppo.yml"
    recipe.write_text(yaml.safe_dump({"default": {"policy": "MlpPolicy", "n_steps": 64, "batch_size": 64,
                                                  "normalize": True, "frame_stack": 3}}))
    run = train("ppo", ENV, seed=0, out=tmp_path, hyperparams=recipe, progress=False, **TINY_KWARGS)
    agent = SB3Agent(str(run / "model.zip"))
    assert agent.frame_stack == 3 and not agent.stateless
    assert agent.model.observation_space.shape == (3 * state_layout("state").size,)
    venv = VecNormalize.load(str(run / "vecnormalize_final.pkl"), DummyVecEnv([lambda: gym.make(ENV)]))
    venv.training, venv.norm_reward = False, False
    stacked = VecFrameStack(venv, 3)
    for _ in range(2):  # the second pass after reset: the agent starts from zeros again
        stacked.seed(4)
        obs = stacked.reset()
        agent.reset(4)
        for _ in range(6):
            expected, _ = agent.model.predict(obs, deterministic=True)
            np.testing.assert_allclose(agent.act(venv.get_original_obs()[0]), expected[0], rtol=1e-5, atol=1e-6)
            obs, *_ = stacked.step(expected)
    recipe.write_text(yaml.safe_dump({"default": {"frame_stack": 0}}))
    with pytest.raises(ConfigError, match="frame_stack=0"):
        train("ppo", ENV, out=tmp_path / "bad", hyperparams=recipe, progress=False, **TINY_KWARGS)


def test_recurrent_ppo_trains_and_its_agent_keeps_the_lstm_state_per_episode(tmp_path):
    """``--algo ppo_lstm`` (sb3-contrib's RecurrentPPO): the agent carries the LSTM state through
    an episode, so the same observation acts differently later in it, and reset starts it over."""
    recipe = tmp_path / "ppo_lstm.yml"
    recipe.write_text(yaml.safe_dump({"default": {"policy": "MlpLstmPolicy", "n_steps": 64, "batch_size": 64,
                                                  "normalize": True,
                                                  "policy_kwargs": "dict(lstm_hidden_size=8, net_arch=[16])"}}))
    run = train("ppo_lstm", ENV, seed=0, out=tmp_path, hyperparams=recipe, progress=False, **TINY_KWARGS)
    agent = SB3Agent(str(run / "model.zip"))
    assert type(agent.model).__name__ == "RecurrentPPO" and agent.recurrent and not agent.stateless
    obs, _ = gym.make(ENV).reset(seed=2)
    first = [agent.act(obs) for _ in range(3)]
    agent.reset(2)
    again = [agent.act(obs) for _ in range(3)]
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(first[0], first[2])  # the state carried over changed the action
