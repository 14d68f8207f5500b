"""evaluate.py runs end to end and writes the DESIGN.md JSON contract; its library parts on their own."""

from __future__ import annotations

import json
import runpy
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

from skygrip_agents import evaluate, make_agent
from skygrip_agents.common import parse_env_kwargs, write_json
from skygrip_agents.evaluation import wilson_interval
from skygrip_env import ConfigError

ROOT = Path(__file__).resolve().parents[1]
KEYS = {"env", "agent", "episodes", "seed", "success_rate", "success_ci95", "ee_error_final_median_m",
        "ee_error_final_p90_m", "time_to_success_median_s", "flower_contact_rate", "crash_rate",
        "sim_seconds", "wall_seconds", "per_episode"}
EPISODE_KEYS = {"seed", "success", "ee_error_final_m", "time_to_success_s", "termination_reason"}


def _cli(*args: str, cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "evaluate.py"), *args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(50, 100)
    assert abs(lo - 0.4038) < 1e-3 and abs(hi - 0.5962) < 1e-3
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and abs(hi - 0.2775) < 1e-3
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)


def test_env_kwargs_are_parsed_to_python_values():
    kwargs = parse_env_kwargs(["obs_mode=rgbd", "wind_speed=1.0", "num_flowers=2",
                               "terminate_on_success=False"])
    assert kwargs == {"obs_mode": "rgbd", "wind_speed": 1.0, "num_flowers": 2, "terminate_on_success": False}
    with pytest.raises(ConfigError, match="not key=value"):
        parse_env_kwargs(["no_equals_sign"])


def test_json_is_written_atomically(tmp_path):
    path = tmp_path / "out" / "s.json"
    write_json(path, {"a": 1})
    write_json(path, {"a": [1, 2]})  # replaces the file whole
    assert json.loads(path.read_text()) == {"a": [1, 2]}
    assert [p.name for p in path.parent.iterdir()] == ["s.json"]  # no temporary file left
    with pytest.raises(TypeError):
        write_json(path, {"a": object()})  # not JSON: the old file stays, no temporary file
    assert json.loads(path.read_text()) == {"a": [1, 2]}
    assert [p.name for p in path.parent.iterdir()] == ["s.json"]


def test_perception_reaches_the_expert():
    env = gym.make("SkyGrip-Align-v0", obs_mode="rgbd")
    try:
        assert make_agent("expert", env).settings.perception == "classical"
        assert make_agent("expert", env, perception="learned").settings.perception == "learned"
        with pytest.raises(ConfigError, match="perception"):
            make_agent("expert", env, perception="sonar")
    finally:
        env.close()


def test_expert_settings_reach_the_expert():
    """``expert:K=V,K=V`` sets ExpertSettings fields, over the task preset, and nothing else."""
    env = gym.make("SkyGrip-Approach-v0", obs_mode="rgbd")
    try:
        plain = make_agent("expert", env).settings
        agent = make_agent("expert:camera_margin=0,solve_every=2", env)
        assert (agent.settings.camera_margin, agent.settings.solve_every) == (0.0, 2)
        assert plain.camera_margin == 0.01 and plain.solve_every != 2
        assert agent.settings.standoff == plain.standoff  # the env's standoff still reaches it
        with pytest.raises(ConfigError, match="camera_margin"):  # out of range: the field's own check
            make_agent("expert:camera_margin=0.5", env)
    finally:
        env.close()


@pytest.mark.slow
def test_cli_expert_end_to_end(tmp_path):
    out = tmp_path / "out.json"
    result = _cli("--env", "SkyGrip-Align-v0", "--agent", "expert", "--episodes", "2", "--seed", "5",
                  "--json", str(out), "--plot", str(tmp_path / "plots"), "--video", str(tmp_path / "video"),
                  "--no-progress", "--env-kwargs", "wind_speed=0.3", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "success rate" in result.stdout
    summary = json.loads(out.read_text())
    assert KEYS <= summary.keys()
    assert summary["episodes"] == 2 and summary["seed"] == 5 and summary["agent"] == "expert"
    assert [e["seed"] for e in summary["per_episode"]] == [5, 6]
    for episode in summary["per_episode"]:
        assert EPISODE_KEYS <= episode.keys()
    assert summary["success_rate"] == 1.0
    lo, hi = summary["success_ci95"]
    assert 0.0 <= lo <= summary["success_rate"] <= hi <= 1.0
    assert sorted(p.name for p in (tmp_path / "plots").glob("*.png")) == [
        "episode_5.png", "episode_6.png", "final_error_hist.png"]
    logs = sorted((tmp_path / "plots" / "logs").glob("*.json"))
    assert len(logs) == 2
    log = json.loads(logs[0].read_text())
    assert {"time", "uav_pos", "arm_q", "ee_pos", "target", "fsm_state", "action"} <= log.keys()
    assert len(log["time"]) == len(log["action"]) > 0 and log["fsm_state"][-1] in ("HOLD", "DONE")
    videos = list((tmp_path / "video").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 10_000


@pytest.mark.slow
def test_workers_give_the_serial_results(tmp_path):
    """--workers 2 (spawned processes) writes the JSON and logs of --workers 1, wall time and
    provenance aside."""
    outputs = {}
    for workers in ("1", "2"):
        out = tmp_path / workers
        result = _cli("--env", "SkyGrip-Align-v0", "--episodes", "4", "--seed", "100000",
                      "--workers", workers, "--json", str(out / "s.json"), "--logs", str(out / "logs"),
                      "--no-progress", cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        summary = json.loads((out / "s.json").read_text())
        summary.pop("wall_seconds")
        provenance = summary.pop("provenance")  # the command and the date differ
        assert f"--workers {workers}" in provenance["command"]
        assert provenance["seeds"] == {"first": 100000, "episodes": 4}
        logs = {p.name: p.read_text() for p in sorted((out / "logs").glob("*.json"))}
        outputs[workers] = (summary, logs)
    serial, parallel = outputs["1"], outputs["2"]
    assert [e["seed"] for e in serial[0]["per_episode"]] == [100000, 100001, 100002, 100003]
    assert parallel[0] == serial[0]
    assert parallel[1] == serial[1] and len(serial[1]) == 4


def test_random_and_zero_agents_score(tmp_path):
    main = runpy.run_path(str(ROOT / "evaluate.py"), run_name="evaluate_cli")["main"]
    for agent in ("random", "zero"):
        summary = main(["--env", "SkyGrip-Hover-v0", "--agent", agent, "--episodes", "2", "--workers", "1",
                        "--no-progress", "--json", str(tmp_path / f"{agent}.json")])
        assert KEYS <= summary.keys()
        assert summary["success_rate"] == 0.0  # neither can hold a 5 cm hover
        assert json.loads((tmp_path / f"{agent}.json").read_text())["per_episode"] == summary["per_episode"]
    run = evaluate("SkyGrip-Hover-v0", "random", episodes=2, seed=3)
    assert [r["seed"] for r in run.results] == [3, 4] and [log.seed for log in run.logs] == [3, 4]
    with pytest.raises(ConfigError, match="episodes"):
        evaluate("SkyGrip-Hover-v0", "zero", episodes=0)


def _corrupt_model(folder: Path) -> Path:
    path = folder / "model.zip"
    path.write_bytes(b"not a zip file" * 10)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("args, message", [
    (["--env-kwargs", "wind_speed"], "'wind_speed' is not key=value"),
    (["--env-kwargs", "wind_speed=fast"], "wind_speed='fast' is not a number"),
    (["--env-kwargs", "colour=red"], "unknown parameter 'colour'"),
    (["--agent", "teleport"], "agent 'teleport' is unknown"),
    (["--agent", "expert:warp=9"], "'warp' is not an ExpertSettings field"),
    (["--agent", "expert:camera_margin"], "'camera_margin' is not K=V"),
    (["--agent", "expert:solve_every=0"], "solve_every"),
    (["--agent", "sb3:{tmp}/missing.zip", "--workers", "1"], "no model file"),
    (["--agent", "sb3:{tmp}/missing.zip", "--workers", "2"], "no model file"),  # raised in a worker
    (["--agent", "sb3:ppo:{corrupt}"], "cannot load"),
])
def test_cli_errors_are_one_line(tmp_path, args, message):
    corrupt = _corrupt_model(tmp_path)
    args = [a.format(tmp=tmp_path, corrupt=corrupt) for a in args]
    result = _cli("--env", "SkyGrip-Hover-v0", "--episodes", "4", "--no-progress", "--json",
                  str(tmp_path / "s.json"), *args, cwd=tmp_path, timeout=300)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 1, result.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], result.stderr
    assert not (tmp_path / "s.json").exists()


@pytest.mark.parametrize("args, message", [
    (["--env", "SkyGrip-Juggle-v0"], "argument --env: invalid choice: 'SkyGrip-Juggle-v0'"),
    (["--episodes", "0"], "argument --episodes: must be >= 1"),
    (["--perception", "sonar"], "argument --perception: invalid choice"),
])
def test_cli_usage_errors_are_one_line(tmp_path, args, message):
    result = _cli(*args, cwd=tmp_path, timeout=300)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith("evaluate.py: error: ") and message in lines[0], lines


@pytest.mark.parametrize("flag", ["--plot", "--video", "--logs"])
def test_outputs_for_single_episodes_refuse_the_report_seeds(tmp_path, flag):
    """A report run writes its table only: nothing to replay a report-seed episode from."""
    result = _cli("--env", "SkyGrip-Hover-v0", "--episodes", "2", "--seed", "199999", flag, str(tmp_path / "out"),
                  "--workers", "1", cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    assert "report seeds (200000 up)" in result.stderr and not (tmp_path / "out").exists()
