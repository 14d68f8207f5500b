"""benchmarks/offpolicy_diagnostics.py: returns, and the critic's values of a run's checkpoints against them."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from skygrip_agents.learning import train
from skygrip_env import ConfigError

_SPEC = importlib.util.spec_from_file_location(
    "offpolicy_diagnostics", Path(__file__).resolve().parents[1] / "benchmarks" / "offpolicy_diagnostics.py")
diagnostics = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(diagnostics)


def test_discounted_returns_and_the_steps_compared():
    returns, keep = diagnostics.discounted_returns([1.0, 1.0, 1.0], 0.5, terminated=True)
    np.testing.assert_allclose(returns, [1.75, 1.5, 1.0])
    assert keep.all()  # a termination: nothing follows, every step's return is whole
    returns, keep = diagnostics.discounted_returns([0.0] * 10, 0.5, terminated=False)
    # truncated: 0.5 ** steps_left <= 0.01 keeps the steps with 7 or more steps left (t = 0..3)
    assert keep.tolist() == [True] * 4 + [False] * 6


def test_a_sac_run_is_diagnosed_per_checkpoint(tmp_path):
    hp = tmp_path / "sac.yml"
    tiny = {"n_envs": 2, "total_timesteps": 300, "learning_starts": 100, "buffer_size": 2000, "batch_size": 32,
            "policy_kwargs": "dict(net_arch=[16, 16])"}
    hp.write_text(yaml.safe_dump({"default": {**tiny, "gamma": 0.95}}))
    run = train("sac", "SkyGrip-Hover-v0", hyperparams=hp, eval_freq=10_000, checkpoint_freq=150, out=tmp_path,
                progress=False)
    out = tmp_path / "diag.json"
    diagnostics.main([str(run), "--episodes", "1", "--json", str(out)])
    report = json.loads(out.read_text())
    entry = report["runs"][str(run)]
    assert entry["algo"] == "sac" and entry["gamma"] == pytest.approx(0.95)
    assert list(entry["checkpoints"]) == ["150", "300", "final"]
    for result in entry["checkpoints"].values():
        assert result["steps_compared"] > 0 and result["ent_coef"] > 0
        assert result["q_bias"] == pytest.approx(result["q_mean"] - result["return_mean"])
    assert "train/ent_coef" in entry["tensorboard"] or not entry["tensorboard"]


def test_report_seeds_and_on_policy_runs_are_refused(tmp_path):
    with pytest.raises(SystemExit):
        diagnostics.main([str(tmp_path), "--seed", "200000"])
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.yml").write_text(yaml.safe_dump({}))
    (run / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "env": "SkyGrip-Hover-v0"}))
    with pytest.raises(ConfigError, match="not off-policy"):
        diagnostics.training_env(run)
