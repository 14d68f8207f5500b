"""benchmarks/rl_baselines.py's bookkeeping: recipe names and which run folder scores a recipe's seed."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import yaml

from skygrip_agents.learning import recipe_path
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
    assert rl_baselines.split_recipe_algo("ppo_curriculum") == ("ppo", False)
    with pytest.raises(ConfigError, match="not ALGO:ENV"):
        rl_baselines.parse_recipe("ppo")
    with pytest.raises(ConfigError, match="env 'SkyGrip-Nope-v0' is unknown"):
        rl_baselines.parse_recipe("ppo:SkyGrip-Nope-v0")
    # Every recipe of the table has its packaged hyperparameter file.
    for algo, _ in rl_baselines.RECIPES:
        assert recipe_path(algo).is_file(), algo


def test_find_run_takes_the_newest_matching_folder(tmp_path):
    env = "SkyGrip-Hover-v0"
    _run(tmp_path, "ppo", env, 1, seed=0)
    newest = _run(tmp_path, "ppo", env, 3, seed=0)
    _run(tmp_path, "ppo", env, 2, seed=1)
    longer = _run(tmp_path, "ppo", env, 4, seed=0, total_timesteps=5000)
    plain = _run(tmp_path, "tqc", env, 1, seed=0)
    her = _run(tmp_path, "tqc", env, 2, seed=0, her=True)
    curriculum = _run(tmp_path, "ppo", env, 5, seed=0, curriculum={"start": 0.2})
    assert rl_baselines.find_run(tmp_path, "ppo", env, 0, timesteps=1000) == newest
    assert rl_baselines.find_run(tmp_path, "ppo", env, 0) == longer
    assert rl_baselines.find_run(tmp_path, "tqc", env, 0) == plain
    assert rl_baselines.find_run(tmp_path, "tqc_her", env, 0) == her
    assert rl_baselines.find_run(tmp_path, "ppo_curriculum", env, 0) == curriculum  # and not for "ppo"
    with pytest.raises(ConfigError, match=r"seed 2.*seeds found: 0, 1"):
        rl_baselines.find_run(tmp_path, "ppo", env, 2)


def test_the_table_gives_each_seeds_contacts_beside_the_mean():
    runs = [{"seed": k, "success_rate": sr, "ee_error_final_median_m": 0.01 * (k + 1),
             "flower_contact_rate": c, "crash_rate": 0.0, "train_wall_seconds": 60.0,
             "env_steps_per_second": 100.0, "env_steps": 1000, "model": "best"}
            for k, (sr, c) in enumerate([(0.63, 0.30), (0.84, 0.15), (0.95, 0.08)])]
    row = {"env": "SkyGrip-Approach-v0", "algo": "ppo", **rl_baselines.aggregate(runs)}
    assert row["flower_contact_rate_per_seed"] == [0.30, 0.15, 0.08]
    assert row["flower_contact_rate_mean"] == pytest.approx(0.53 / 3)
    table = rl_baselines.format_table([row])
    assert "17.7% (30 / 15 / 8%)" in table
    one = {"env": "SkyGrip-Hover-v0", "algo": "sac", **rl_baselines.aggregate(runs[:1])}
    assert "| 30.0% |" in rl_baselines.format_table([one])  # one seed: the rate alone
