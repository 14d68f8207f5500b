"""randomize_faults: a fault set per episode from the env's RNG, seeded, named in the reset's info."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_env import FAULT_DISTRIBUTION, FAULT_GROUPS, ConfigError

ENV = "SkyGrip-Align-v0"


def _episode(env, seed: int, steps: int = 60):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-0.2, 0.2, 6).astype(np.float32))
        trace.append(obs)
        if terminated or truncated:
            break
    return info, np.array(trace)


def test_off_by_default_draws_nothing():
    env = gym.make(ENV)
    _, info = env.reset(seed=3)
    assert "faults" not in info
    assert env.unwrapped._faults is None  # no fault machinery at all: the default tasks are unchanged


def test_same_seed_same_faults_and_episode():
    a, b = gym.make(ENV, randomize_faults=True), gym.make(ENV, randomize_faults=True)
    for seed in (100_001, 100_002):
        info_a, trace_a = _episode(a, seed)
        info_b, trace_b = _episode(b, seed)
        assert info_a["faults"] == info_b["faults"]
        np.testing.assert_array_equal(trace_a, trace_b)


def test_flowers_placed_as_without_randomization():
    plain, randomized = gym.make(ENV), gym.make(ENV, randomize_faults=True)
    for seed in range(5):
        np.testing.assert_array_equal(plain.reset(seed=seed)[1]["target_pos"],
                                      randomized.reset(seed=seed)[1]["target_pos"])


def test_draws_cover_every_group_within_their_ranges():
    env = gym.make(ENV, randomize_faults=True)
    seen: set[str] = set()
    for seed in range(40):
        drawn = env.reset(seed=seed)[1]["faults"]
        seen |= set(drawn)
        for key, value in drawn.items():
            low, high = FAULT_DISTRIBUTION[key]
            values = [v for v in value if v != 1.0] if key == "rotor_efficiency" else [value]
            assert len(values) <= 1 or key != "rotor_efficiency"
            assert all(low <= v <= high for v in values), (key, value)
    assert seen == {key for keys in FAULT_GROUPS.values() for key in keys}


def test_drawn_faults_take_effect():
    env = gym.make(ENV, randomize_faults={"probability": 1.0, "mass_scale": (1.25, 1.25),
                                          "action_latency": (0.04, 0.04), "wind_speed": (2.0, 2.0)})
    core = env.unwrapped
    nominal = gym.make(ENV).unwrapped
    nominal.reset(seed=0)
    _, info = env.reset(seed=0)
    body = core._body_id
    assert core.model.body_mass[body] == pytest.approx(1.25 * nominal.model.body_mass[body])
    assert info["faults"]["action_latency"] == 0.04
    assert np.linalg.norm(core._wind.mean) == pytest.approx(2.0)
    assert core._faults._delay_steps == 2  # 40 ms at 50 Hz
    # probability 0: the env's own arguments in force, mass back at nominal
    env2 = gym.make(ENV, randomize_faults={"probability": 0.0}, mass_scale=1.1)
    _, info = env2.reset(seed=0)
    assert info["faults"] == {}
    assert env2.unwrapped.model.body_mass[body] == pytest.approx(1.1 * nominal.model.body_mass[body])


@pytest.mark.parametrize(("value", "message"), [
    ("yes", "must be False, True or a mapping"),
    ({"wind": (0, 1)}, "unknown key 'wind'"),
    ({"wind_speed": (0, 9)}, r"randomize_faults\['wind_speed'\]\[1\]=9.0 is out of range"),
    ({"mass_scale": (1.2, 0.9)}, "low must not exceed high"),
    ({"probability": 2}, "probability"),
    ({"gust_std": 1.0}, "must be a \\(low, high\\) pair"),
])
def test_bad_distributions_are_refused_by_name(value, message):
    with pytest.raises(ConfigError, match=message):
        gym.make(ENV, randomize_faults=value)
