"""benchmarks/rl_baselines.py's bookkeeping: recipe names and which run folder scores a recipe's seed."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import yaml

from skygrip_env import ConfigError

_SPEC = importlib.util.spec_from_file_location(
    "rl_baselines", Path(__file__).resolve().parents[1] / "benchmarks" / "rl_baselines.py")
rl_baselines = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(rl_baselines)


def _run(root: Path, algo: str, env: str, n: int, seed: int, **config) -> Path:
    run = root / algo / f"{env}_{n}"
    run.mkdir(parents=True)
    (run / "args.yml").write_text(yaml.safe_dump({"algo": algo, "env": env, "seed": seed}))
    (run / "config.yml").write_text(yaml.safe_dump({"total_timesteps": 1000, **config}))
    return run


def test_recipe_names():
    assert rl_baselines.parse_recipe("TQC_HER:SkyGrip-Hover-v0") == ("tqc_her", "SkyGrip-Hover-v0")
    assert rl_baselines.split_recipe_algo("tqc_her") == ("tqc", True)
    assert rl_baselines.split_recipe_algo("sac") == ("sac", False)
    with pytest.raises(ConfigError, match="not ALGO:ENV"):
        rl_baselines.parse_recipe("ppo")
    with pytest.raises(ConfigError, match="env 'SkyGrip-Nope-v0' is unknown"):
        rl_baselines.parse_recipe("ppo:SkyGrip-Nope-v0")
    # Every recipe of the table has its hyperparameter file.
    root = Path(__file__).resolve().parents[1] / "hyperparams"
    for algo, _ in rl_baselines.RECIPES:
        assert (root / f"{algo}.yml").is_file(), algo


def test_find_run_takes_the_newest_matching_folder(tmp_path):
    env = "SkyGrip-Hover-v0"
    _run(tmp_path, "ppo", env, 1, seed=0)
    newest = _run(tmp_path, "ppo", env, 3, seed=0)
    _run(tmp_path, "ppo", env, 2, seed=1)
    longer = _run(tmp_path, "ppo", env, 4, seed=0, total_timesteps=5000)
    plain = _run(tmp_path, "tqc", env, 1, seed=0)
    her = _run(tmp_path, "tqc", env, 2, seed=0, her=True)
    assert rl_baselines.find_run(tmp_path, "ppo", env, 0, timesteps=1000) == newest
    assert rl_baselines.find_run(tmp_path, "ppo", env, 0) == longer
    assert rl_baselines.find_run(tmp_path, "tqc", env, 0) == plain
    assert rl_baselines.find_run(tmp_path, "tqc_her", env, 0) == her
    with pytest.raises(ConfigError, match=r"seed 2.*seeds found: 0, 1"):
        rl_baselines.find_run(tmp_path, "ppo", env, 2)
