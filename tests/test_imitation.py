"""BC and DAgger (plain torch): fitting, saving and loading, run folders, evaluate.py and shipping."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from skygrip_agents.learning import TorchPolicyAgent, fit, load_policy, save_policy, train_bc, train_dagger
from skygrip_env import ConfigError, state_layout

ROOT = Path(__file__).resolve().parents[1]


def _states(n: int, seed: int = 0) -> np.ndarray:
    env = gym.make("SkyGrip-Align-v0")
    out = []
    for i in range(n):
        obs, _ = env.reset(seed=seed + i)
        out.append(obs)
    return np.array(out)


def test_fit_learns_a_mapping_and_round_trips(tmp_path):
    states = _states(64)
    layout = state_layout("state")
    # A target the heading frame makes simple: the action follows the target's offset in that frame.
    from skygrip_env import to_heading_frame

    actions = np.stack([np.clip(np.r_[to_heading_frame(s, "state")[layout.target_rel] * 5, 0, 0, 0], -1, 1)
                        for s in states]).astype(np.float32)
    policy, first = fit(states, actions, epochs=1, seed=0)
    policy, last = fit(states, actions, epochs=300, seed=0)
    assert last < 0.2 * first
    save_policy(tmp_path / "policy.pt", policy, {"obs_dim": layout.size, "act_dim": 6, "hidden": [256, 256],
                                                 "obs_frame": "heading"})
    agent = TorchPolicyAgent(tmp_path / "policy.pt")
    import torch

    with torch.no_grad():
        want = policy(torch.as_tensor(np.stack([to_heading_frame(states[3], "state")])))[0].numpy()
    np.testing.assert_array_equal(agent.act(states[3]), want)
    assert np.all(np.abs(agent.act(states[5])) <= 1.0)


def test_bad_policy_files_are_named(tmp_path):
    with pytest.raises(ConfigError, match="no policy file"):
        load_policy(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(ConfigError, match="cannot load .*junk.pt as a SkyGrip torch policy"):
        load_policy(tmp_path / "junk.pt")
    with pytest.raises(ConfigError, match="need as many"):
        fit(np.zeros((3, 32)), np.zeros((2, 6)))


def test_dagger_writes_a_run_that_evaluate_py_scores(tmp_path):
    run = train_dagger("SkyGrip-Align-v0", rounds=2, episodes_per_round=2, out=tmp_path, epochs=2)
    config = yaml.safe_load((run / "config.yml").read_text())
    assert [r["round"] for r in config["round_log"]] == [0, 1]
    assert config["round_log"][0]["success_flown"] == 1.0  # round 0 flies the expert
    assert config["round_log"][1]["samples"] > config["round_log"][0]["samples"]
    out = tmp_path / "eval.json"
    subprocess.run([sys.executable, str(ROOT / "evaluate.py"), "--env", "SkyGrip-Align-v0", "--agent",
                    f"torch:{run / 'policy.pt'}", "--episodes", "1", "--seed", "5", "--json", str(out),
                    "--no-progress"], check=True, capture_output=True, timeout=300)
    assert json.loads(out.read_text())["episodes"] == 1
    with pytest.raises(ConfigError, match="obs_mode='state'"):
        train_dagger("SkyGrip-Align-v0", env_kwargs={"obs_mode": "rgbd"}, out=tmp_path)
    with pytest.raises(ConfigError, match="report seeds"):
        train_dagger("SkyGrip-Align-v0", seed=199_000, out=tmp_path)


def test_bc_trains_from_a_minari_dataset(tmp_path, monkeypatch):
    from skygrip_agents.learning import collect_demos

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    collect_demos("SkyGrip-Align-v0", 2, "skygrip/align/bc-unit-v0", seed=11, ref_episodes=1)
    run = train_bc("SkyGrip-Align-v0", "skygrip/align/bc-unit-v0", out=tmp_path, epochs=3)
    settings = load_policy(run / "policy.pt")[1]
    assert settings["dataset"] == "skygrip/align/bc-unit-v0" and settings["algo"] == "bc"
    assert yaml.safe_load((run / "timing.yml").read_text())["samples"] > 50
    with pytest.raises(ConfigError, match="recorded on SkyGrip-Align-v0, not SkyGrip-Hover-v0"):
        train_bc("SkyGrip-Hover-v0", "skygrip/align/bc-unit-v0", out=tmp_path)
    # DAgger from the same dataset: round 0 is BC on it (nothing flown), round 1 adds the
    # learner's own episode to the dataset's pairs.
    samples = yaml.safe_load((run / "timing.yml").read_text())["samples"]
    run = train_dagger("SkyGrip-Align-v0", rounds=2, episodes_per_round=1, out=tmp_path, epochs=1,
                       dataset_id="skygrip/align/bc-unit-v0")
    log = yaml.safe_load((run / "config.yml").read_text())["round_log"]
    assert log[0]["samples"] == samples and log[0]["episodes"] == 0 and log[0]["success_flown"] is None
    assert log[1]["episodes"] == 1 and log[1]["samples"] > samples
    assert load_policy(run / "policy.pt")[1]["dataset"] == "skygrip/align/bc-unit-v0"
    with pytest.raises(ConfigError, match="recorded on SkyGrip-Align-v0, not SkyGrip-Hover-v0"):
        train_dagger("SkyGrip-Hover-v0", rounds=1, out=tmp_path, dataset_id="skygrip/align/bc-unit-v0")
    with pytest.raises(ConfigError, match="drop env_kwargs"):
        train_dagger("SkyGrip-Align-v0", rounds=1, out=tmp_path, env_kwargs={"wind_speed": 1.0},
                     dataset_id="skygrip/align/bc-unit-v0")


def test_train_py_bc_needs_a_dataset(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), "--algo", "bc", "--env",
                           "SkyGrip-Align-v0", "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode != 0
    assert "--algo bc needs --dataset" in proc.stderr


def test_shipped_torch_policies_are_listed_and_load(tmp_path):
    from skygrip_agents.learning import available, policy_dir

    run = train_dagger("SkyGrip-Hover-v0", rounds=1, episodes_per_round=1, out=tmp_path / "runs", epochs=1)
    folder = tmp_path / "policies" / "SkyGrip-Hover-v0" / "dagger"
    folder.mkdir(parents=True)
    (folder / "policy.pt").write_bytes((run / "policy.pt").read_bytes())
    assert "dagger" in available("SkyGrip-Hover-v0", root=tmp_path / "policies")["SkyGrip-Hover-v0"]
    folder = policy_dir("SkyGrip-Hover-v0", "dagger", root=tmp_path / "policies")
    agent = TorchPolicyAgent(folder / "policy.pt")
    obs, _ = gym.make("SkyGrip-Hover-v0").reset(seed=0)
    assert agent.act(obs).shape == (6,)


def test_expert_labelling_another_policy_estimates_from_what_was_flown():
    """DAgger's teacher: told the action actually flown, its disturbance estimate stays honest."""
    from skygrip_agents import ExpertAgent

    def estimate(tell: bool) -> float:
        env = gym.make("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0)
        expert = ExpertAgent.for_env("SkyGrip-Align-v0", control_dt=env.unwrapped.control_dt)
        obs, _ = env.reset(seed=1)
        expert.reset(1)
        flown = np.array([-0.02, 0.0, 0.0, 0.0, 0.0, 0.0], dtype=np.float32)  # near hover, no rates
        for _ in range(40):
            expert.act(obs)
            if tell:
                expert.applied(flown)
            obs, *_ = env.step(flown)
        return float(np.linalg.norm(expert._observer.force))

    assert estimate(tell=True) < 0.5 * estimate(tell=False)
    with pytest.raises(ConfigError, match="expected \\(6,\\)"):
        ExpertAgent.for_env("SkyGrip-Align-v0").applied(np.zeros(4))


def test_fine_features_widen_the_input_and_round_trip(tmp_path):
    from skygrip_agents.learning import FitSettings, policy_record, prepare_states

    states = _states(8)
    plain, fine = prepare_states(states, "heading"), prepare_states(states, "heading", fine_features=True)
    assert fine.shape == (8, plain.shape[1] + 6)
    np.testing.assert_array_equal(fine[:, :plain.shape[1]], plain)
    layout = state_layout("state")
    np.testing.assert_allclose(fine[:, -6:-3], np.tanh(plain[:, layout.target_rel] / 0.1), rtol=1e-6)
    assert np.all(np.abs(fine[:, -6:]) < 1.0)
    actions = np.zeros((8, 6), np.float32)
    policy, _ = fit(states, actions, epochs=2, fine_features=True)
    settings = policy_record("bc", "SkyGrip-Align-v0", "heading", FitSettings(), {}, fine_features=True)
    assert settings["obs_dim"] == fine.shape[1] and settings["fine_features"] is True
    save_policy(tmp_path / "policy.pt", policy, settings)
    agent = TorchPolicyAgent(tmp_path / "policy.pt")
    import torch

    with torch.no_grad():
        expected = policy(torch.as_tensor(fine[:1]))[0].numpy()
    np.testing.assert_allclose(agent.act(states[0]), expected, rtol=1e-6)


def test_train_py_beta_is_for_dagger(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), "--algo", "bc", "--env",
                           "SkyGrip-Align-v0", "--dataset", "x", "--beta", "0.7", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "--beta is for dagger and student" in proc.stderr, proc.stderr
    run = train_dagger("SkyGrip-Hover-v0", rounds=2, episodes_per_round=1, beta=0.8, out=tmp_path, epochs=1)
    log = yaml.safe_load((run / "config.yml").read_text())["round_log"]
    assert log[1]["expert_share"] == pytest.approx(0.8)


def test_hold_margin_feeds_the_policy_a_target_moved_out_along_the_normal(tmp_path):
    from skygrip_agents.learning import aim_short, policy_dir, set_hold_margin

    shipped = policy_dir("SkyGrip-Approach-v0", "dagger") / "policy.pt"
    set_hold_margin(shipped, tmp_path / "policy.pt", 0.03)
    set_hold_margin(shipped, tmp_path / "plain.pt", 0.0)
    plain, held = TorchPolicyAgent(tmp_path / "plain.pt"), TorchPolicyAgent(tmp_path / "policy.pt")
    assert held.hold_margin == 0.03 and plain.hold_margin == 0.0
    weights = "net.0.weight"
    np.testing.assert_array_equal(held.policy.state_dict()[weights], plain.policy.state_dict()[weights])
    layout = state_layout("state")
    obs, _ = gym.make("SkyGrip-Approach-v0").reset(seed=5)
    moved = aim_short(obs, 0.03)
    np.testing.assert_allclose(moved[layout.target_rel] - obs[layout.target_rel],
                               0.03 * obs[layout.target_normal], atol=1e-7)
    np.testing.assert_array_equal(np.delete(moved, np.r_[layout.target_rel]),
                                  np.delete(obs, np.r_[layout.target_rel]))
    np.testing.assert_array_equal(held.act(obs), plain.act(moved))
    assert not np.array_equal(held.act(obs), plain.act(obs))


def test_hold_margin_out_of_range_is_refused(tmp_path):
    from skygrip_agents.learning import PolicyInputs, policy_dir, set_hold_margin

    with pytest.raises(ConfigError, match=r"PolicyInputs.hold_margin=0.2 is out of range; allowed: \[0.0, 0.05\]"):
        PolicyInputs.of({"hold_margin": 0.2})
    with pytest.raises(ConfigError, match="hold_margin=-0.01"):
        set_hold_margin(policy_dir("SkyGrip-Approach-v0", "dagger") / "policy.pt", tmp_path / "p.pt", -0.01)
    assert not (tmp_path / "p.pt").exists()


def test_a_held_policy_hovers_its_margin_further_out(tmp_path):
    """Flown to the end, the shipped Approach DAgger (3 cm margin) holds its end-effector 2-4 cm
    further out along the flower's normal than its weights with no margin, and still succeeds."""
    from skygrip_agents.learning import policy_dir, set_hold_margin

    shipped = policy_dir("SkyGrip-Approach-v0", "dagger") / "policy.pt"
    set_hold_margin(shipped, tmp_path / "plain.pt", 0.0)
    agents = {0.0: TorchPolicyAgent(tmp_path / "plain.pt"), 0.03: TorchPolicyAgent(shipped)}
    assert agents[0.03].hold_margin == 0.03
    env = gym.make("SkyGrip-Approach-v0", hold_time=3.0)
    out = {}
    for margin, agent in agents.items():
        obs, info = env.reset(seed=11)
        along = []
        for _ in range(600):
            obs, _, term, trunc, info = env.step(agent.act(obs))
            along.append(float((np.asarray(info["ee_pos"]) - info["target_pos"]) @ info["target_normal"]))
            if term or trunc:
                break
        assert info["is_success"], margin
        out[margin] = np.median(along[-50:])
    assert 0.02 <= out[0.03] - out[0.0] <= 0.04, out


def test_stack_history_repeats_the_first_observation_then_slides():
    from skygrip_agents.learning import stack_history

    episode = np.arange(4 * 3, dtype=np.float32).reshape(4, 3)
    stacked = stack_history(episode, 2)
    assert stacked.shape == (4, 3, 3)
    np.testing.assert_array_equal(stacked[0], episode[[0, 0, 0]])
    np.testing.assert_array_equal(stacked[1], episode[[0, 0, 1]])
    np.testing.assert_array_equal(stacked[3], episode[[1, 2, 3]])
    np.testing.assert_array_equal(stack_history(episode, 0)[:, 0], episode)


def test_a_history_policy_reads_the_past_observations_it_was_fitted_on(tmp_path):
    """``history=2``: the input is three prepared frames, oldest first; the agent keeps the
    episode's observations and ``reset`` forgets them, so the same episode acts the same twice."""
    from skygrip_agents.learning import FitSettings, policy_record, prepare_states, stack_history

    env = gym.make("SkyGrip-Align-v0")
    obs, _ = env.reset(seed=3)
    episode = [obs]
    for _ in range(5):
        obs, *_ = env.step(env.action_space.sample() * 0.2)
        episode.append(obs)
    episode = np.array(episode)
    stacked = stack_history(episode, 2)
    frames = prepare_states(stacked, "heading")
    assert frames.shape == (6, 3 * state_layout("state").size)
    np.testing.assert_array_equal(frames[:, -state_layout("state").size:], prepare_states(episode, "heading"))
    policy, _ = fit(stacked, np.zeros((6, 6), np.float32), epochs=2)
    settings = policy_record("dagger", "SkyGrip-Align-v0", "heading", FitSettings(), {}, history=2)
    assert settings["obs_dim"] == frames.shape[1] and settings["history"] == 2
    save_policy(tmp_path / "policy.pt", policy, settings)
    agent = TorchPolicyAgent(tmp_path / "policy.pt")
    assert not agent.stateless
    import torch

    with torch.no_grad():
        expected = policy(torch.as_tensor(frames)).numpy()
    for _ in range(2):  # a second episode after reset sees the same stacks
        agent.reset(3)
        acted = np.stack([agent.act(o) for o in episode])
        np.testing.assert_allclose(acted, expected, rtol=1e-5, atol=1e-6)
    with pytest.raises(ConfigError, match="history=17"):
        policy_record("dagger", "SkyGrip-Align-v0", "heading", FitSettings(), {}, history=17)


def test_dagger_with_history_flies_and_records_it(tmp_path):
    run = train_dagger("SkyGrip-Align-v0", rounds=2, episodes_per_round=1, out=tmp_path, epochs=1, history=3)
    policy, record = load_policy(run / "policy.pt")
    assert record["history"] == 3 and record["obs_dim"] == 4 * state_layout("state").size
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), "--algo", "ppo", "--history", "2",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "--history is for the imitation algorithms" in proc.stderr
