"""scripts/ship_policy.py: the train.py command recorded beside a shipped policy."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("ship_policy", ROOT / "scripts" / "ship_policy.py")
ship_policy = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ship_policy)


def test_train_command_keeps_the_flags_that_change_the_run_and_drops_defaults():
    student = {"algo": "student", "env": "SkyGrip-Approach-v0", "seed": 0, "controller": "pretrained:bc",
               "near_weight": 1.0, "scan": True, "perception_steps": 1800, "eval_freq": 20000,
               "eval_episodes": 10, "env_kwargs": [], "beta": None, "fine_features": False}
    assert ship_policy.train_command(student) == (
        "python train.py --algo student --env SkyGrip-Approach-v0 --seed 0 --controller pretrained:bc "
        "--near-weight 1.0 --scan --perception-steps 1800")
    dagger = {"algo": "dagger", "env": "SkyGrip-Approach-v0", "seed": 0, "rounds": 8, "beta": 0.8,
              "fine_features": True, "epochs": 60, "episodes_per_round": 40, "eval_freq": 50000}
    assert ship_policy.train_command(dagger) == (
        "python train.py --algo dagger --env SkyGrip-Approach-v0 --seed 0 --rounds 8 --fine-features "
        "--beta 0.8")
    ppo = {"algo": "ppo", "env": "SkyGrip-Align-v0", "seed": 1, "eval_freq": 50000, "eval_episodes": 10}
    assert ship_policy.train_command(ppo) == (
        "python train.py --algo ppo --env SkyGrip-Align-v0 --seed 1 --eval-freq 50000")


def test_hold_margin_ships_the_runs_weights_with_the_margin(tmp_path, monkeypatch):
    import pytest
    import torch
    import yaml

    from skygrip_agents.learning import TorchPolicyAgent, train_dagger
    from skygrip_env import ConfigError

    monkeypatch.setattr(ship_policy, "POLICIES", tmp_path / "policies")
    run = train_dagger("SkyGrip-Hover-v0", rounds=1, episodes_per_round=1, out=tmp_path / "runs", epochs=1)
    (run / "args.yml").write_text(yaml.safe_dump({"algo": "dagger", "env": "SkyGrip-Hover-v0", "seed": 0}))
    out = ship_policy.ship(run, rl=False, result=None, hold_margin=0.02)
    assert TorchPolicyAgent(out / "policy.pt").hold_margin == 0.02
    shipped, trained = (torch.load(p, weights_only=True) for p in (out / "policy.pt", run / "policy.pt"))
    assert all(torch.equal(shipped["state_dict"][k], v) for k, v in trained["state_dict"].items())
    assert "hold_margin" not in trained["settings"]
    assert yaml.safe_load((out / "config.yml").read_text())["hold_margin"] == 0.02
    assert (out / "command.txt").read_text().splitlines() == [
        "python train.py --algo dagger --env SkyGrip-Hover-v0 --seed 0",
        "python scripts/ship_policy.py RUN --hold-margin 0.02"]
    with pytest.raises(ConfigError, match=r"--hold-margin=0.5 must be within \[0, 0.05\] m"):
        ship_policy.ship(run, rl=False, result=None, hold_margin=0.5)
    with pytest.raises(ConfigError, match="--clearance-reflex applies to camera-only student runs"):
        ship_policy.ship(run, rl=False, result=None, clearance_reflex=0.01)
    with pytest.raises(ConfigError, match="--track-check applies to camera-only student runs"):
        ship_policy.ship(run, rl=False, result=None, track_check=True)
    her = tmp_path / "her"
    her.mkdir()
    (her / "args.yml").write_text(yaml.safe_dump({"algo": "sac", "env": "SkyGrip-Hover-v0", "seed": 0,
                                                  "her": True}))
    with pytest.raises(ConfigError, match="applies to state observations; .* is a HER"):
        ship_policy.ship(her, rl=False, result=None, hold_margin=0.02)


def test_hold_margin_ships_with_an_sb3_run_and_moves_the_target_it_sees(tmp_path, monkeypatch):
    """An SB3 run shipped with --hold-margin: the model is the run's, config.yml carries the
    margin, and the agent acts as the plain one does on the observation moved out along the normal."""
    import gymnasium as gym
    import numpy as np
    import yaml

    from skygrip_agents.learning import SB3Agent, aim_short, policy_dir

    monkeypatch.setattr(ship_policy, "POLICIES", tmp_path / "policies")
    shipped = policy_dir("SkyGrip-Approach-v0", "ppo")
    run = tmp_path / "run"
    run.mkdir()
    shutil.copyfile(shipped / "model.zip", run / "best_model.zip")
    for name in ("config.yml", "args.yml", "vecnormalize.pkl"):
        shutil.copyfile(shipped / name, run / name)
    out = ship_policy.ship(run, rl=False, result=None, hold_margin=0.02)
    assert (out / "model.zip").read_bytes() == (run / "best_model.zip").read_bytes()
    assert yaml.safe_load((out / "config.yml").read_text())["hold_margin"] == 0.02
    last = (out / "command.txt").read_text().splitlines()[-1]
    assert last == "python scripts/ship_policy.py RUN --hold-margin 0.02"
    held = SB3Agent(str(out / "model.zip"), stats=out / "vecnormalize.pkl")  # as pretrained: loads it
    plain = SB3Agent(str(run / "best_model.zip"))
    assert held.hold_margin == 0.02 and plain.hold_margin == 0.0
    env = gym.make("SkyGrip-Approach-v0")
    obs, _ = env.reset(seed=3)
    env.close()
    np.testing.assert_array_equal(held.act(obs), plain.act(aim_short(obs, 0.02)))
    assert not np.array_equal(held.act(obs), plain.act(obs))


def test_sb3_agent_refuses_a_bad_hold_margin_in_its_config(tmp_path):
    import pytest
    import yaml

    from skygrip_agents.learning import SB3Agent, policy_dir
    from skygrip_env import ConfigError

    shipped = policy_dir("SkyGrip-Hover-v0", "ppo")
    for name in ("model.zip", "args.yml", "vecnormalize.pkl"):
        shutil.copyfile(shipped / name, tmp_path / name)
    config = yaml.safe_load((shipped / "config.yml").read_text())
    (tmp_path / "config.yml").write_text(yaml.safe_dump({**config, "hold_margin": 0.3}))
    with pytest.raises(ConfigError, match=r"config.yml: PolicyInputs.hold_margin=0.3 is out of range; "
                                          r"allowed: \[0.0, 0.05\]"):
        SB3Agent(str(tmp_path / "model.zip"))


def test_a_student_ships_with_the_reflex_and_the_track_check(tmp_path, monkeypatch):
    import pytest
    import torch
    import yaml

    from skygrip_agents.learning import CNNPolicy, policy_dir, set_settings
    from skygrip_agents.learning.student import StudentAgent
    from skygrip_env import ConfigError

    monkeypatch.setattr(ship_policy, "POLICIES", tmp_path / "policies")
    run = tmp_path / "run"
    run.mkdir()
    for name in ("policy.pt", "args.yml", "config.yml"):
        shutil.copyfile(policy_dir("SkyGrip-Approach-v0", "student") / name, run / name)
    set_settings(run / "policy.pt", run / "policy.pt", track_check=False)  # as the run wrote it
    out = ship_policy.ship(run, rl=False, result=None, clearance_reflex=0.01, track_check=True)
    agent = StudentAgent(out / "policy.pt")
    assert agent.track_check and agent.clearance_reflex == 0.01
    assert yaml.safe_load((out / "config.yml").read_text())["track_check"] is True
    assert (out / "command.txt").read_text().splitlines()[-1] == (
        "python scripts/ship_policy.py RUN --clearance-reflex 0.01 --track-check")
    shipped, trained = (torch.load(p, weights_only=True) for p in (out / "policy.pt", run / "policy.pt"))
    assert all(torch.equal(shipped["state_dict"][k], v) for k, v in trained["state_dict"].items())
    plain = ship_policy.ship(run, rl=False, result=None, clearance_reflex=0.01)
    assert not StudentAgent(plain / "policy.pt").track_check
    stateless = {k: v for k, v in trained["settings"].items() if k != "controller"} | {"track": False}
    torch.save({"state_dict": CNNPolicy(int(stateless["obs_dim"]), int(stateless["act_dim"])).state_dict(),
                "settings": stateless}, run / "policy.pt")  # a stateless student: no track to check
    with pytest.raises(ConfigError, match="--track-check needs a student that keeps a track"):
        ship_policy.ship(run, rl=False, result=None, track_check=True)


def _hover_dagger_run(tmp_path: Path, monkeypatch) -> tuple[Path, Path]:
    """(an empty policies folder ship_policy writes into, a one-round Hover DAgger run)."""
    from skygrip_agents.learning import train_dagger

    policies = tmp_path / "policies"
    policies.mkdir()
    (policies / "index.yml").write_text("# index\n")
    monkeypatch.setattr(ship_policy, "POLICIES", policies)
    return policies, train_dagger("SkyGrip-Hover-v0", rounds=1, episodes_per_round=1, out=tmp_path / "runs",
                                  epochs=1)


def test_name_ships_under_its_own_name_and_rl_points_there(tmp_path, monkeypatch):
    import pytest
    import yaml

    from skygrip_env import ConfigError

    policies, run = _hover_dagger_run(tmp_path, monkeypatch)
    (run / "args.yml").write_text(yaml.safe_dump({"algo": "dagger", "env": "SkyGrip-Hover-v0", "seed": 0}))
    out = ship_policy.ship(run, rl=True, result=None, name="rl_robust")
    assert out == policies / "SkyGrip-Hover-v0" / "rl_robust"
    assert {p.name for p in out.iterdir()} >= {"policy.pt", "args.yml", "command.txt"}
    assert yaml.safe_load((policies / "index.yml").read_text()) == {"SkyGrip-Hover-v0": {"rl": "rl_robust"}}
    with pytest.raises(ConfigError, match="--name='rl'"):
        ship_policy.ship(run, rl=False, result=None, name="rl")


def test_shipping_writes_provenance_with_the_runs_commit_and_file_hashes(tmp_path, monkeypatch):
    import yaml

    from skygrip_agents.common import sha256

    _, run = _hover_dagger_run(tmp_path, monkeypatch)
    trained = yaml.safe_load((run / "provenance.yml").read_text())
    assert isinstance(trained["command"], str) and trained["command"]
    assert {"git", "packages", "machine", "python", "date"} <= set(trained)
    assert trained["packages"]["mujoco"] and trained["machine"]["cores"] >= 1
    out = ship_policy.ship(run, rl=False, result=None, name="dagger_x")
    record = yaml.safe_load((out / "provenance.yml").read_text())
    timing = yaml.safe_load((run / "timing.yml").read_text())
    assert record["training"] == {**trained, "wall_seconds": timing["wall_seconds"]}
    assert record["command"][0].startswith("python train.py --algo dagger --env SkyGrip-Hover-v0")
    assert set(record["files"]) == {p.name for p in out.iterdir()} - {"provenance.yml"}
    assert all(record["files"][name] == sha256(out / name) for name in record["files"])


def _provenance_folders() -> list[Path]:
    policies = ROOT / "skygrip_agents" / "learning" / "policies"
    shipped = sorted({p.parent for pattern in ("*/*/model.zip", "*/*/policy.pt") for p in policies.glob(pattern)})
    return shipped + [ROOT / "skygrip_agents" / "perception" / "weights"]


def test_every_shipped_policy_and_the_detector_carry_the_hashes_of_their_files():
    """A shipped file changed without ``scripts/ship_policy.py`` (or a file added or removed beside
    it) no longer matches its ``provenance.yml``."""
    import yaml

    from skygrip_agents.common import file_hashes

    folders = _provenance_folders()
    assert len(folders) >= 12
    for folder in folders:
        record = yaml.safe_load((folder / "provenance.yml").read_text())
        assert record["files"] == file_hashes(folder), f"{folder} differs from its provenance.yml"
        assert record["command"], folder
