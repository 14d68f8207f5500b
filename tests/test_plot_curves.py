"""scripts/plot_curves.py: learning curves and the final-success table from fake run folders."""

from __future__ import annotations

import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "plot_curves.py"


def _plot_curves() -> dict:
    return runpy.run_path(str(SCRIPT), run_name="plot_curves")


def _fake_run(runs: Path, algo: str, env_id: str, n: int, seed: int, success: list[list[int]],
              step: int = 1000) -> Path:
    """A run folder with evaluations.npz (one row of 0/1 outcomes per evaluation) and args.yml."""
    run = runs / algo / f"{env_id}_{n}"
    run.mkdir(parents=True)
    successes = np.array(success, dtype=bool)
    k = len(successes)
    np.savez(run / "evaluations.npz", timesteps=step * np.arange(1, k + 1), results=np.zeros(successes.shape),
             ep_lengths=np.full(successes.shape, 500), successes=successes)
    (run / "args.yml").write_text(yaml.safe_dump({"algo": algo, "env": env_id, "seed": seed}))
    return run


def test_curves_table_and_figures(tmp_path, capsys):
    runs = tmp_path / "runs"
    hover, align = "SkyGrip-Hover-v0", "SkyGrip-Align-v0"
    _fake_run(runs, "ppo", hover, 1, 0, [[0, 0], [1, 0], [1, 1]])
    _fake_run(runs, "ppo", hover, 2, 1, [[0, 0], [0, 0], [1, 0], [1, 1]])  # one more evaluation
    _fake_run(runs, "sac", hover, 1, 0, [[0, 1], [1, 1]])
    _fake_run(runs, "sac", align, 1, 2, [[0, 0], [0, 1]])
    no_success = runs / "td3" / f"{align}_1"  # an env without is_success: no successes array
    no_success.mkdir(parents=True)
    np.savez(no_success / "evaluations.npz", timesteps=np.array([1000]), results=np.zeros((1, 2)),
             ep_lengths=np.zeros((1, 2)))

    rows = _plot_curves()["main"]([str(runs), "--out", str(tmp_path / "plots")])
    by = {(r["env"], r["algo"]): r for r in rows}
    assert set(by) == {(hover, "ppo"), (hover, "sac"), (align, "sac")}
    ppo = by[hover, "ppo"]
    assert ppo["seeds"] == [0, 1] and ppo["final_steps"] == [3000, 4000]
    assert ppo["final_success_mean"] == pytest.approx(1.0) and ppo["final_success_std"] == 0.0
    # The mean curve runs on the shortest run's steps (1000..3000): [0, 0.25, 0.75].
    assert ppo["best_success_mean"] == pytest.approx(0.75)
    assert by[hover, "sac"]["final_success_mean"] == 1.0 and by[align, "sac"]["seeds"] == [2]
    for env_id in (hover, align):
        png = tmp_path / "plots" / f"{env_id}_success.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    captured = capsys.readouterr()
    assert f"| {hover} | ppo | 2 (0,1) | 3000-4000 | 100.0% +- 0.0% | 75.0% |" in captured.out
    assert "no successes recorded" in captured.err


def test_grouping_aligns_seeds_by_env_steps():
    mod = _plot_curves()
    curve = mod["Curve"]
    a = curve("ppo", "E", 0, Path("a"), np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.5, 1.0]))
    b = curve("ppo", "E", 1, Path("b"), np.array([1.0, 2.0]), np.array([1.0, 1.0]))
    grid, rates = mod["_aligned"]([a, b])
    np.testing.assert_array_equal(grid, [1.0, 2.0])
    np.testing.assert_array_equal(rates, [[0.0, 0.5], [1.0, 1.0]])


@pytest.mark.parametrize("make, message", [
    (lambda p: None, "does not exist"),
    (lambda p: p.mkdir(), "evaluations.npz found"),
])
def test_cli_errors_are_one_line(tmp_path, make, message):
    runs = tmp_path / "runs"
    make(runs)
    result = subprocess.run([sys.executable, str(SCRIPT), str(runs)], capture_output=True, text=True,
                            timeout=120, cwd=tmp_path)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 1 and len(lines) == 1 and lines[0].startswith("error: ") \
        and message in lines[0], result.stderr


def test_recipes_are_separate_lines(tmp_path):
    """Runs of one algorithm with another frame, fine features, HER, clearance, facing or closing
    reward, curriculum or budget are not seeds of one line."""
    runs = tmp_path / "runs"
    env = "SkyGrip-Approach-v0"
    recipes = [{"obs_frame": "heading", "total_timesteps": 1000},
               {"obs_frame": "heading", "fine_features": True, "total_timesteps": 1000},
               {"obs_frame": "heading", "fine_features": True, "total_timesteps": 1000},
               {"obs_frame": "heading", "fine_features": True, "total_timesteps": 1000,
                "env_kwargs": {"terminate_on_success": False, "clearance_reward": 2.0}},
               {"obs_frame": "heading", "fine_features": True, "total_timesteps": 1000,
                "env_kwargs": {"terminate_on_success": False, "facing_reward": 1.0}},
               {"obs_frame": "heading", "fine_features": True, "total_timesteps": 1000,
                "env_kwargs": {"facing_reward": 1.0, "approach_reward": 1.0}},
               {"obs_frame": "heading", "fine_features": True, "total_timesteps": 1000,
                "env_kwargs": {"facing_reward": 1.0, "approach_reward": 1.0, "closing_reward": 20.0}},
               {"obs_frame": "heading", "fine_features": True, "total_timesteps": 1000,
                "curriculum": {"start": 0.2, "step": 0.2, "success": 0.6, "episodes": 40},
                "env_kwargs": {"facing_reward": 1.0, "approach_reward": 1.0, "closing_reward": 20.0}}]
    for n, config in enumerate(recipes, start=1):
        run = _fake_run(runs, "ppo", env, n, seed=n, success=[[0, 1], [1, 1]])
        (run / "config.yml").write_text(yaml.safe_dump(config))
    her = _fake_run(runs, "tqc", env, 1, seed=0, success=[[0, 0]])
    (her / "config.yml").write_text(yaml.safe_dump({"her": True, "total_timesteps": 1000}))
    rows = _plot_curves()["main"]([str(runs), "--out", str(tmp_path / "plots")])
    lines = {r["algo"]: r["seeds"] for r in rows}
    assert lines == {"ppo, heading frame, 1k steps": [1],
                     "ppo, heading frame, fine features, 1k steps": [2, 3],
                     "ppo, heading frame, fine features, clearance reward 2, 1k steps": [4],
                     "ppo, heading frame, fine features, facing reward 1, 1k steps": [5],
                     "ppo, heading frame, fine features, facing reward 1, approach reward 1, 1k steps": [6],
                     "ppo, heading frame, fine features, facing reward 1, approach reward 1, "
                     "closing reward 20, 1k steps": [7],
                     "ppo, heading frame, fine features, facing reward 1, approach reward 1, "
                     "closing reward 20, curriculum, 1k steps": [8],
                     "tqc, HER, 1k steps": [0]}
