"""A short fuzz run (benchmarks/fuzz.py runs 10^5 steps per case): no exceptions, nothing non-finite."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

import skygrip_env

_spec = importlib.util.spec_from_file_location(
    "fuzz", Path(__file__).resolve().parents[1] / "benchmarks" / "fuzz.py")
fuzz = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzz)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", skygrip_env.ENV_IDS)
@pytest.mark.parametrize("action_mode", fuzz.ACTION_MODES)
def test_random_actions_under_random_kwargs(env_id, action_mode):
    result = fuzz.fuzz(env_id, action_mode, steps=600, seed=7)
    assert result["steps"] == 600 and result["episodes"] >= 1
    assert result["exceptions"] == 0, result["first_error"]
    assert result["non_finite"] == 0
