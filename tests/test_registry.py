"""The agent registry: one parser of --agent specs, the Agent protocol every agent satisfies,
the one SB3-style predict they share, and a user's own agent through py:MODULE:FACTORY."""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from skygrip_agents import AGENT_KINDS, Agent, AgentSpec, ReportsMode, check_agent_name, evaluate, make_agent
from skygrip_env import ConfigError

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/user_agents.py, "a user's package"


@pytest.fixture
def align():
    env = gym.make("SkyGrip-Align-v0")
    yield env
    env.close()


def test_an_unknown_spec_lists_every_kind_in_one_line():
    for bad in ("teleport", "sb3:", "expert:", "pretrained", ""):
        with pytest.raises(ConfigError) as err:
            check_agent_name(bad)
        message = str(err.value)
        assert "\n" not in message and "is unknown; use" in message
        for kind in AGENT_KINDS.values():
            assert kind.usage in message


@pytest.mark.parametrize("spec", ["expert", "expert:solve_every=2", "random", "zero", "pretrained:rl",
                                  "pretrained:dagger", "py:user_agents:hover"])
def test_every_agent_satisfies_the_protocol_and_predicts_like_sb3(align, spec):
    agent = make_agent(spec, align)
    assert isinstance(agent, Agent)
    obs, _ = align.reset(seed=3)
    agent.reset(seed=3)
    if hasattr(agent, "predict"):  # every agent the package builds shares SB3Predict; a user's need not
        single, state = agent.predict(obs)
        batch, _ = agent.predict(obs[None], episode_start=np.array([False]))
        assert single.shape == (6,) and batch.shape == (1, 6) and state is None
    assert align.action_space.contains(np.asarray(agent.act(obs), dtype=np.float32))


def test_a_stateful_agent_refuses_a_batch_a_stateless_one_acts_row_by_row(align):
    obs, _ = align.reset(seed=0)
    with pytest.raises(ConfigError, match="batch of 2.*stateful"):
        make_agent("expert", align).predict(np.stack([obs, obs]))
    zero = make_agent("zero", align)
    actions, _ = zero.predict(np.stack([obs, obs, obs]))
    assert actions.shape == (3, 6)


def test_the_mission_expert_shares_the_guard():
    env = gym.make("SkyGrip-Pollinate-v0")
    obs, _ = env.reset(seed=0)
    expert = make_agent("expert", env)
    assert type(expert).__name__ == "MissionExpert" and isinstance(expert, ReportsMode)
    with pytest.raises(ConfigError, match="batch of 2"):
        expert.predict(np.stack([obs, obs]))
    env.close()


def test_a_users_agent_is_scored_by_the_metric():
    run = evaluate("SkyGrip-Hover-v0", "py:user_agents:hover", episodes=2, seed=0)
    summary = run.summary()
    assert summary["agent"] == "py:user_agents:hover" and summary["episodes"] == 2
    assert [r["seed"] for r in summary["per_episode"]] == [0, 1]


@pytest.mark.parametrize("spec, message", [
    ("py:user_agents", "expected py:MODULE:FACTORY"),
    ("py:no_such_module_here:make", "cannot import no_such_module_here"),
    ("py:user_agents:missing", "has no callable 'missing'"),
])
def test_a_bad_py_spec_is_one_clear_line(spec, message):
    with pytest.raises(ConfigError, match=message):
        check_agent_name(spec)


def test_a_factory_that_returns_no_agent_is_refused(align):
    with pytest.raises(ConfigError, match="is not an agent; it needs reset"):
        make_agent("py:user_agents:not_an_agent", align)


def test_an_agent_spec_travels_to_worker_processes():
    spec = AgentSpec("expert:camera_margin=0", "learned")
    assert pickle.loads(pickle.dumps(spec)) == spec
    with pytest.raises(ConfigError, match="perception"):
        AgentSpec("expert", "sonar")
    with pytest.raises(ConfigError, match="is unknown"):
        AgentSpec("teleport")


def test_workers_build_a_users_agent_from_its_spec():
    """Two worker processes play the same episodes as one process (the spec is rebuilt there)."""
    serial = evaluate("SkyGrip-Hover-v0", "py:user_agents:hover", episodes=2, seed=5).results
    parallel = evaluate("SkyGrip-Hover-v0", "py:user_agents:hover", episodes=2, seed=5, workers=2).results
    assert serial == parallel
