"""scripts/select_checkpoint.py: an SB3 run's model picked on development seeds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from skygrip_agents import evaluate
from skygrip_agents.learning import candidates, select_checkpoint, train
from skygrip_env import ConfigError

ROOT = Path(__file__).resolve().parents[1]
ENV = "SkyGrip-Hover-v0"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    return train("ppo", ENV, seed=0, out=out, timesteps=512, n_envs=2, eval_freq=256, eval_episodes=1,
                 checkpoint_freq=256, progress=False)


def test_every_candidate_is_scored_and_the_best_is_copied(run):
    names = [name for name, _, _ in candidates(run)]
    assert names == ["best_model", "checkpoint_256", "checkpoint_512"]
    record = select_checkpoint(run, episodes=3, seed=7000)
    scores = {c["name"]: c["score"] for c in record["candidates"]}
    assert set(scores) == set(names)
    for c in record["candidates"]:
        assert c["score"] == pytest.approx(c["success_rate"] - c["flower_contact_rate"])
    assert scores[record["selected"]] == max(scores.values())
    chosen = dict((n, m) for n, m, _ in candidates(run))[record["selected"]]
    selected = run / "selected"
    assert (selected / "best_model.zip").read_bytes() == chosen.read_bytes()
    assert (selected / "vecnormalize.pkl").is_file() and (selected / "config.yml").is_file()
    assert json.loads((selected / "selection.json").read_text()) == record
    # The selected folder scores as the candidate did on the same seeds.
    again = evaluate(ENV, f"sb3:{selected / 'best_model.zip'}", 3, 7000).summary()
    chosen_record = next(c for c in record["candidates"] if c["name"] == record["selected"])
    assert again["success_rate"] == chosen_record["success_rate"]
    assert again["ee_error_final_median_m"] == pytest.approx(chosen_record["ee_error_final_median_m"])


def test_selection_refuses_the_report_seeds_and_a_run_without_models(run, tmp_path):
    with pytest.raises(ConfigError, match="development seeds"):
        select_checkpoint(run, episodes=10, seed=199_995)
    with pytest.raises(ConfigError, match="no best_model.zip and no checkpoints"):
        select_checkpoint(tmp_path, episodes=2, env_id=ENV)
    with pytest.raises(ConfigError, match="no such folder"):
        select_checkpoint(tmp_path / "missing", episodes=2)


def test_cli_prints_the_candidates(run, capsys):
    from importlib import util

    spec = util.spec_from_file_location("select_checkpoint", ROOT / "scripts" / "select_checkpoint.py")
    module = util.module_from_spec(spec)
    spec.loader.exec_module(module)
    record = module.main([str(run), "--episodes", "2", "--workers", "1", "--no-progress"])
    out = capsys.readouterr().out
    assert f"{record['selected']}" in out and "<- selected" in out
    with pytest.raises(SystemExit, match="error: .*development seeds"):
        module.main([str(run), "--episodes", "2", "--seed", "200000", "--no-progress"])
    windy = module.main([str(run), "--episodes", "2", "--workers", "1", "--no-progress",
                         "--env-kwargs", "wind_speed=2.0"])
    assert windy["env_kwargs"] == {"wind_speed": 2.0}
    with pytest.raises(SystemExit, match="error: .*wind_speed"):
        module.main([str(run), "--episodes", "2", "--workers", "1", "--no-progress", "--env-kwargs", "wind_speed=-1"])


def _recipe(tmp_path, select) -> Path:
    import yaml

    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump({"default": {"policy": "MlpPolicy", "n_steps": 64, "batch_size": 64,
                                                "normalize": True, "select_checkpoint": select}}))
    return path


def test_a_recipe_with_select_checkpoint_selects_after_training(tmp_path):
    """``select_checkpoint`` in the YAML: train() ends with the selection, and the benchmark scores it."""
    import importlib.util

    run = train("ppo", ENV, seed=0, out=tmp_path / "runs", timesteps=256, n_envs=2, eval_freq=128,
                eval_episodes=1, checkpoint_freq=128, progress=False,
                hyperparams=_recipe(tmp_path, {"episodes": 2, "seed": 7000}))
    record = json.loads((run / "selected" / "selection.json").read_text())
    assert (record["episodes"], record["seed"]) == (2, 7000)
    assert [c["name"] for c in record["candidates"]] == ["best_model", "checkpoint_128", "checkpoint_256"]
    spec = importlib.util.spec_from_file_location("rl_baselines", ROOT / "benchmarks" / "rl_baselines.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    facts = bench.run_facts(run)
    assert facts["model"] == "selected" and facts["model_path"] == str(run / "selected" / "best_model.zip")


@pytest.mark.parametrize("select, message", [
    ({"episodes": 0}, "episodes=0 must be an integer >= 1"),
    ({"seed": 199_990, "episodes": 20}, "below the report seeds"),
    ({"seeds": 3}, "must be true or a mapping"),
])
def test_a_bad_select_checkpoint_fails_before_a_run_folder_is_made(tmp_path, select, message):
    with pytest.raises(ConfigError, match=message):
        train("ppo", ENV, seed=0, out=tmp_path / "runs", timesteps=256, n_envs=1, progress=False,
              hyperparams=_recipe(tmp_path, select))
    assert not (tmp_path / "runs").exists()
