"""The flower-safety shield (skygrip_agents.expert.shield): it stops an agent that pushes at the
flower, leaves a careful one alone, reports its overrides, and refuses what it cannot model."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from skygrip_agents import evaluate, make_agent
from skygrip_agents.control import QuadModel
from skygrip_agents.expert import ShieldedAgent, keepout_clearance
from skygrip_env import ConfigError

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/user_agents.py: the pusher

SEEDS = 150_000  # development seeds


@pytest.mark.parametrize("env_id", ["SkyGrip-Align-v0", "SkyGrip-Approach-v0"])
def test_the_shield_never_lets_a_pusher_touch_the_flower(env_id):
    bare = evaluate(env_id, "py:user_agents:pusher", episodes=3, seed=SEEDS).summary()
    shielded = evaluate(env_id, "shielded:py:user_agents:pusher", episodes=3, seed=SEEDS).summary()
    assert bare["flower_contact_rate"] == 1.0  # unshielded it touches every time
    assert shielded["flower_contact_rate"] == 0.0
    assert shielded["ee_clearance_min_m"] > 0.0
    assert all(r["shield_override_steps"] > 0 for r in shielded["per_episode"])
    assert 0.0 < shielded["shield_override_rate"] < 1.0
    assert shielded["shield_override_episodes"] == 1.0


def test_a_careful_agent_flies_as_without_the_shield():
    """The expert at default settings: the same success and contacts, and it is rarely overridden."""
    bare = evaluate("SkyGrip-Align-v0", "expert", episodes=3, seed=SEEDS).summary()
    shielded = evaluate("SkyGrip-Align-v0", "shielded:expert", episodes=3, seed=SEEDS).summary()
    assert shielded["success_rate"] == bare["success_rate"] == 1.0
    assert shielded["flower_contact_rate"] == 0.0
    assert shielded["shield_override_rate"] < 0.05


def test_without_a_flower_the_shield_passes_every_action():
    """Hover's target is a point in free space: nothing to keep clear of, the actions unchanged."""
    env = gym.make("SkyGrip-Hover-v0")
    agent, reference = make_agent("shielded:random", env), make_agent("random", gym.make("SkyGrip-Hover-v0"))
    obs, _ = env.reset(seed=SEEDS)
    agent.reset(seed=3)
    reference.reset(seed=3)
    for _ in range(30):
        action = agent.act(obs)
        np.testing.assert_array_equal(action, reference.act(obs))
        obs, *_ = env.step(action)
    assert agent.override_steps == 0 and agent.steps == 30
    assert agent.fsm_state == "INNER"


def test_keepout_clearance_measures_the_parts_against_the_flower():
    x = QuadModel.hover_state((0.0, 0.0, 1.0))
    traj = np.stack([x, x])
    arm = np.zeros(2)
    # level at 1 m, the arm straight (the plate 0.16 m ahead of the body, 0.29 m below it); a flower
    # facing -x, its pollination point 0.5 m ahead at the plate's height: every part well clear
    assert np.all(keepout_clearance(traj, (0.5, 0.0, 1.0 - 0.2), (-1.0, 0.0, 0.0), arm) > 0.2)
    # a flower 2 cm ahead of the front rotors' tips, at the body's height: they are the nearest part
    gap = keepout_clearance(traj, (0.105 + 0.0635 + 0.02, 0.0, 1.0), (-1.0, 0.0, 0.0), arm)
    assert gap == pytest.approx(np.full(2, 0.02), abs=1e-9)
    # behind the flower's face: inside the keep-out box
    assert np.all(keepout_clearance(traj, (-0.05, 0.0, 1.0), (-1.0, 0.0, 0.0), arm) < 0.0)


def test_the_shield_refuses_what_it_cannot_model():
    env = gym.make("SkyGrip-Align-v0", action_mode="velocity")
    with pytest.raises(ConfigError, match="rates interface only"):
        make_agent("shielded:zero", env)
    with pytest.raises(ConfigError, match="one shield is enough"):
        evaluate("SkyGrip-Align-v0", "shielded:shielded:zero", episodes=1, seed=SEEDS)
    with pytest.raises(ConfigError, match="one flower's task"):
        make_agent("shielded:zero", gym.make("SkyGrip-Pollinate-v0"))
    with pytest.raises(ConfigError, match="not an agent"):
        ShieldedAgent(object())


def test_the_fault_table_plays_any_agent_and_reports_the_shield(tmp_path):
    import json
    import subprocess

    out = tmp_path / "faults.json"
    subprocess.run([sys.executable, str(Path(__file__).resolve().parents[1] / "benchmarks" / "faults.py"),
                    "--agent", "shielded:zero", "--episodes", "1", "--seed", str(SEEDS), "--only", "mass",
                    "latency", "blackout", "--workers", "1", "--json", str(out)], check=True, capture_output=True)
    table = json.loads(out.read_text())
    assert table["agent"] == "shielded:zero"
    rows = {(r["condition"], r["env"].split("-")[1]) for r in table["rows"]}
    # the state rows of the table (the camera blackout is an rgbd row: left out for a state agent)
    assert rows == {("mass x1.2", "Hover"), ("mass x1.2", "Align"), ("action latency 40 ms", "Hover"),
                    ("action latency 40 ms", "Approach"), ("action latency 40 ms", "Align")}
    assert all("shield_override_rate" in r and r["env_kwargs"]["obs_mode"] == "state" for r in table["rows"])
    # --envs keeps one env's rows (a model trained on it)
    subprocess.run([sys.executable, str(Path(__file__).resolve().parents[1] / "benchmarks" / "faults.py"),
                    "--agent", "zero", "--episodes", "1", "--seed", str(SEEDS), "--only", "mass", "latency",
                    "--envs", "SkyGrip-Align-v0", "--workers", "1", "--json", str(out)],
                   check=True, capture_output=True)
    table = json.loads(out.read_text())
    assert {(r["condition"], r["env"]) for r in table["rows"]} == {("mass x1.2", "SkyGrip-Align-v0"),
                                                                    ("action latency 40 ms", "SkyGrip-Align-v0")}
