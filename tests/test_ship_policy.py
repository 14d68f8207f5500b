"""scripts/ship_policy.py: the train.py command recorded beside a shipped policy."""

from __future__ import annotations

import importlib.util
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

    from skygrip_agents.imitation import TorchPolicyAgent, train_dagger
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
    sb3 = tmp_path / "sb3"
    sb3.mkdir()
    (sb3 / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "env": "SkyGrip-Hover-v0", "seed": 0}))
    with pytest.raises(ConfigError, match="applies to BC / DAgger / student runs"):
        ship_policy.ship(sb3, rl=False, result=None, hold_margin=0.02)
