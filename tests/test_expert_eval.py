"""benchmarks/expert_eval.py scores the same expert as evaluate.py, on every env."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import gymnasium as gym
import pytest

import skygrip_env
from skygrip_agents import make_agent

_SPEC = importlib.util.spec_from_file_location(
    "expert_eval", Path(__file__).resolve().parents[1] / "benchmarks" / "expert_eval.py")
expert_eval = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(expert_eval)


def _settings(agent):
    return getattr(agent, "expert", agent).settings  # the mission expert flies a one-flower expert


@pytest.mark.parametrize("env_id", skygrip_env.ENV_IDS)
def test_the_benchmarks_expert_is_evaluate_pys(env_id):
    env = gym.make(env_id)
    try:
        assert _settings(expert_eval.build_expert(env)) == _settings(make_agent("expert", env))
        # Only what the command line asks for changes: Align keeps its MPPI preset under --feedback.
        fed = _settings(expert_eval.build_expert(env, solve_every=3, feedback=True))
        plain = _settings(make_agent("expert", env))
        assert fed.mppi.feedback and fed.solve_every == 3
        assert fed.mppi.cost == plain.mppi.cost and fed.fsm == plain.fsm
    finally:
        env.close()
