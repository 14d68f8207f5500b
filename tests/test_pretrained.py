"""The shipped-policy registry: names, the ``rl`` index, ``pretrained:NAME`` agents, the Hover policy."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from skygrip_agents import check_agent_name, evaluate, make_agent
from skygrip_agents.learning import SB3Agent, pretrained
from skygrip_env import ENV_IDS, ConfigError

HOVER = "SkyGrip-Hover-v0"
HOVER_SEEDS = range(2000, 2010)


def _fake_policy(root: Path, env_id: str = HOVER, algo: str = "ppo", stats: bool = False) -> Path:
    """An untrained PPO model (0 learning steps) saved as ``root/env_id/algo/``, with args.yml."""
    from stable_baselines3 import PPO

    folder = root / env_id / algo
    folder.mkdir(parents=True)
    env = gym.make(env_id)
    try:
        PPO("MlpPolicy", env, n_steps=64, batch_size=64, device="cpu", seed=0).save(folder / "model.zip")
        if stats:
            from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

            normalize = VecNormalize(DummyVecEnv([lambda: gym.make(env_id)]), norm_reward=False)
            normalize.obs_rms.mean[:] = 0.25
            normalize.save(str(folder / "vecnormalize.pkl"))
    finally:
        env.close()
    (folder / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "env": env_id, "seed": 0}))
    return folder


def _index(root: Path, mapping: dict) -> None:
    root.mkdir(parents=True, exist_ok=True)
    (root / "index.yml").write_text(yaml.safe_dump(mapping))


@pytest.fixture
def policies(tmp_path, monkeypatch) -> Path:
    """An empty policies folder that the registry (and make_agent) use by default."""
    root = tmp_path / "policies"
    _index(root, {})
    monkeypatch.setattr(pretrained, "POLICIES", root)
    return root


def test_the_package_index_is_a_mapping():
    assert isinstance(pretrained.read_index(), dict)
    assert set(ENV_IDS) <= set(pretrained.available())


def test_nothing_shipped_says_so(policies):
    assert pretrained.available() == {env: [] for env in ENV_IDS}
    with pytest.raises(ConfigError, match=f"no policies are shipped for {HOVER} yet"):
        pretrained.policy_dir(HOVER, "rl")
    with pytest.raises(ConfigError, match="env 'SkyGrip-Juggle-v0' is unknown"):
        pretrained.policy_dir("SkyGrip-Juggle-v0", "ppo")


def test_unknown_names_list_the_available_ones(tmp_path):
    root = tmp_path / "shipped"
    for algo in ("ppo", "sac"):  # a folder counts once it has model.zip
        (root / HOVER / algo).mkdir(parents=True)
        (root / HOVER / algo / "model.zip").write_bytes(b"")
    (root / HOVER / "td3").mkdir()  # no model: not shipped
    _index(root, {HOVER: {"rl": "sac"}})
    assert pretrained.available(root=root)[HOVER] == ["rl", "ppo", "sac"]
    assert pretrained.available(HOVER, root=root) == {HOVER: ["rl", "ppo", "sac"]}
    with pytest.raises(ConfigError, match=f"pretrained:td3 is unknown for {HOVER}; "
                                          f"available for {HOVER}: rl, ppo, sac"):
        pretrained.policy_dir(HOVER, "td3", root=root)
    with pytest.raises(ConfigError, match="no policies are shipped for SkyGrip-Align-v0 yet"):
        pretrained.policy_dir("SkyGrip-Align-v0", "ppo", root=root)


def test_rl_resolves_through_the_index(tmp_path):
    root = tmp_path / "shipped"
    for algo in ("ppo", "sac"):
        (root / HOVER / algo).mkdir(parents=True)
        (root / HOVER / algo / "model.zip").write_bytes(b"")
    _index(root, {HOVER: {"rl": "sac"}})
    assert pretrained.policy_dir(HOVER, "rl", root=root) == root / HOVER / "sac"
    assert pretrained.policy_dir(HOVER, "ppo", root=root) == root / HOVER / "ppo"
    _index(root, {HOVER: {"rl": "tqc"}})  # the index names a policy that is not there
    assert pretrained.available(HOVER, root=root)[HOVER] == ["ppo", "sac"]
    with pytest.raises(ConfigError, match="names 'tqc' for SkyGrip-Hover-v0 but no tqc policy is shipped; "
                                          "available for SkyGrip-Hover-v0: ppo, sac"):
        pretrained.policy_dir(HOVER, "rl", root=root)
    (root / "index.yml").write_text("- not\n- a mapping\n")
    with pytest.raises(ConfigError, match="must map env ids"):
        pretrained.policy_dir(HOVER, "rl", root=root)


def test_make_agent_loads_a_shipped_policy_and_acts(policies):
    folder = _fake_policy(policies, stats=True)
    _index(policies, {HOVER: {"rl": "ppo"}})
    assert pretrained.available()[HOVER] == ["rl", "ppo"]
    env = gym.make(HOVER)
    try:
        for name in ("pretrained:rl", "pretrained:ppo"):
            agent = make_agent(name, env)
            assert isinstance(agent, SB3Agent) and agent.algo == "ppo"
            np.testing.assert_array_equal(agent._normalize.obs_rms.mean, 0.25)  # vecnormalize.pkl
            obs, _ = env.reset(seed=0)
            agent.reset(seed=0)
            action = agent.act(obs)
            assert env.action_space.contains(np.asarray(action, dtype=np.float32))
        with pytest.raises(ConfigError, match=f"pretrained:sac is unknown for {HOVER}; "
                                              f"available for {HOVER}: rl, ppo"):
            make_agent("pretrained:sac", env)
    finally:
        env.close()
    assert (folder / "model.zip").is_file()


def test_evaluate_scores_a_shipped_policy_and_checks_the_name_first(policies):
    _fake_policy(policies)  # no vecnormalize.pkl: raw observations
    summary = evaluate(HOVER, "pretrained:ppo", episodes=1, seed=0, workers=1).summary()
    assert summary["agent"] == "pretrained:ppo" and summary["episodes"] == 1
    assert check_agent_name("pretrained:ppo") == "pretrained:ppo"  # without an env: not resolved
    with pytest.raises(ConfigError, match="no policies are shipped for SkyGrip-Align-v0 yet"):
        evaluate("SkyGrip-Align-v0", "pretrained:rl", episodes=1, workers=1)


def test_sb3_agent_loads_tqc(tmp_path):
    """``tqc`` comes from sb3-contrib, named or read from args.yml."""
    pytest.importorskip("sb3_contrib")
    from sb3_contrib import TQC

    env = gym.make(HOVER)
    try:
        TQC("MlpPolicy", env, learning_starts=0, buffer_size=10, device="cpu",
            policy_kwargs=dict(net_arch=[8])).save(tmp_path / "model.zip")
        (tmp_path / "args.yml").write_text(yaml.safe_dump({"algo": "tqc"}))
        for spec in (f"tqc:{tmp_path / 'model.zip'}", str(tmp_path / "model.zip")):
            agent = SB3Agent(spec)
            assert type(agent.model).__name__ == "TQC"
            assert env.action_space.contains(np.asarray(agent.act(env.reset(seed=0)[0]), dtype=np.float32))
    finally:
        env.close()


def test_tqc_without_sb3_contrib_is_a_clear_error(tmp_path, monkeypatch):
    (tmp_path / "model.zip").write_bytes(b"")
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)  # import sb3_contrib raises ImportError
    with pytest.raises(ConfigError, match="'tqc' needs sb3-contrib"):
        SB3Agent(f"tqc:{tmp_path / 'model.zip'}")


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "needed"),
                         [(HOVER, 9), ("SkyGrip-Align-v0", 9), ("SkyGrip-Approach-v0", 9)])
def test_shipped_rl_policy_succeeds(env_id, needed):
    """The shipped ``pretrained:rl`` holds the target on >= ``needed`` of 10 seeds (2000..2009), no
    contact (Approach's policy, trained with closing_reward: 97% and no contact on the report seeds,
    10 of these 10 when shipped)."""
    shipped = pretrained.available()[env_id]
    if not shipped:
        pytest.fail(f"no policy is shipped for {env_id}: add {pretrained.POLICIES}/{env_id}/<algo>/ "
                    f"(model.zip, vecnormalize.pkl, config.yml, args.yml, command.txt, result.json) and "
                    f"map it in {pretrained.POLICIES / 'index.yml'} as `{env_id}: {{rl: <algo>}}`")
    if "rl" not in shipped:
        pytest.fail(f"{pretrained.POLICIES / 'index.yml'} names no shipped `rl` policy for {env_id} "
                    f"(shipped: {', '.join(shipped)})")
    run = evaluate(env_id, "pretrained:rl", episodes=len(HOVER_SEEDS), seed=HOVER_SEEDS[0], workers=1)
    failed = [r["seed"] for r in run.results if not r["success"]]
    assert len(HOVER_SEEDS) - len(failed) >= needed, f"pretrained:rl failed on seeds {failed}"
    assert not any(r["termination_reason"] == "flower_contact" for r in run.results)


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "name"), [("SkyGrip-Align-v0", "bc"), ("SkyGrip-Align-v0", "dagger"),
                                              (HOVER, "dagger"), (HOVER, "bc"), ("SkyGrip-Approach-v0", "bc"),
                                              ("SkyGrip-Approach-v0", "dagger")])
def test_shipped_imitation_policy_succeeds(env_id, name):
    """Shipped ``pretrained:bc|dagger``: >= 9 of 10 seeds (2000..2009) succeed, no contact."""
    assert name in pretrained.available()[env_id], f"no {name} policy is shipped for {env_id}"
    run = evaluate(env_id, f"pretrained:{name}", episodes=len(HOVER_SEEDS), seed=HOVER_SEEDS[0], workers=1)
    failed = [r["seed"] for r in run.results if not r["success"]]
    assert len(HOVER_SEEDS) - len(failed) >= 9, f"pretrained:{name} failed on seeds {failed}"
    assert not any(r["termination_reason"] == "flower_contact" for r in run.results)


@pytest.mark.slow
def test_shipped_student_flies_from_the_camera():
    """Shipped ``pretrained:student`` (Align, rgbd only; perception trained with the shipped DAgger
    policy as its control): >= 9 of 10 seeds (2000..2009) succeed, no contact (95% and no contact on
    the report seeds, 10 of these 10 when shipped); it refuses state observations."""
    assert "student" in pretrained.available()["SkyGrip-Align-v0"]
    run = evaluate("SkyGrip-Align-v0", "pretrained:student", episodes=len(HOVER_SEEDS), seed=HOVER_SEEDS[0],
                   env_kwargs={"obs_mode": "rgbd"}, workers=1)
    failed = [r["seed"] for r in run.results if not r["success"]]
    assert len(HOVER_SEEDS) - len(failed) >= 9, f"pretrained:student failed on seeds {failed}"
    assert not any(r["termination_reason"] == "flower_contact" for r in run.results)
    # Approach (perception + the shipped BC policy, with the look-around, the clearance reflex and
    # the track check): 83% and 1% contacts on the report seeds, 10 of these 10 when shipped.
    run = evaluate("SkyGrip-Approach-v0", "pretrained:student", episodes=len(HOVER_SEEDS),
                   seed=HOVER_SEEDS[0], env_kwargs={"obs_mode": "rgbd"}, workers=1)
    failed = [r["seed"] for r in run.results if not r["success"]]
    assert len(HOVER_SEEDS) - len(failed) >= 8, f"pretrained:student (Approach) failed on seeds {failed}"
    assert not any(r["termination_reason"] == "flower_contact" for r in run.results)
    with pytest.raises(ConfigError, match="obs_mode='rgbd'"):
        evaluate("SkyGrip-Align-v0", "pretrained:student", episodes=1, seed=0, workers=1)
