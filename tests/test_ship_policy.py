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
