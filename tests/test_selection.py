"""scripts/select_checkpoint.py: an SB3 run's model picked on development seeds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from skygrip_agents.evaluation import evaluate
from skygrip_agents.selection import candidates, select_checkpoint
from skygrip_agents.training import train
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
        select_checkpoint(run, episodes=10, seed=99_995)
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
        module.main([str(run), "--episodes", "2", "--seed", "100000", "--no-progress"])
