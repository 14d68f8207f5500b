"""The episode-level 5 cm metric: info["is_success"] is the episode's outcome so far.

A scripted "agent" teleports the vehicle each step so that the end-effector sits a
chosen distance from the target (level, facing the flower, hover thrust), which
makes every case exact and independent of any controller.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from skygrip_env import facing_yaw, standoff_uav_pos


def _put_ee(env, place_vehicle, offset_along_normal: float) -> None:
    """Teleport so the end-effector is ``offset`` (m) out from the target along the normal."""
    u = env.unwrapped
    info = u.ground_truth_info()
    target, normal = info["target_pos"], info["target_normal"]
    yaw = facing_yaw(normal)
    ee = target + offset_along_normal * normal
    place_vehicle(env, standoff_uav_pos(ee, yaw), quat=(math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)))


def _run(env, place_vehicle, hover_action, offsets):
    infos = []
    for offset in offsets:
        _put_ee(env, place_vehicle, offset)
        *_, terminated, truncated, info = env.step(hover_action)
        infos.append(info | {"terminated": terminated, "truncated": truncated})
        if terminated or truncated:
            break
    return infos


@pytest.fixture
def calm(make_env):
    def _make(env_id="SkyGrip-Align-v0", **kwargs):
        env = make_env(env_id, wind_speed=0.0, gust_std=0.0, **kwargs)
        env.reset(seed=3)
        return env
    return _make


def test_default_hold_is_required(calm, place_vehicle, hover_action):
    env = calm()
    steps = round(env.unwrapped.hold_time / env.unwrapped.control_dt)  # 1 s at 50 Hz = 50 steps
    infos = _run(env, place_vehicle, hover_action, [0.01] * (steps - 1))
    assert all(i["within_tolerance"] for i in infos)
    assert not any(i["is_success"] or i["success_held"] for i in infos)
    infos = _run(env, place_vehicle, hover_action, [0.01])
    assert infos[-1]["is_success"] and infos[-1]["success_held"] and infos[-1]["terminated"]
    assert infos[-1]["termination_reason"] == "success"


def test_leaving_the_ball_restarts_the_hold(calm, place_vehicle, hover_action):
    env = calm()
    steps = round(env.unwrapped.hold_time / env.unwrapped.control_dt)
    # Inside for all but one step of the hold, out for one step (8 cm), then inside again.
    infos = _run(env, place_vehicle, hover_action, [0.01] * (steps - 1) + [0.08] + [0.01] * (steps - 1))
    assert not infos[steps - 1]["within_tolerance"] and infos[steps - 1]["hold_time"] == 0.0
    assert not any(i["is_success"] for i in infos)
    infos = _run(env, place_vehicle, hover_action, [0.01])
    assert infos[-1]["is_success"]


def test_truncated_inside_the_ball_before_the_hold_is_not_a_success(place_vehicle, hover_action):
    # Align: 400 steps; enter the ball for the last 20 steps (0.4 s < 1 s hold).
    env = gym.make("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0)
    env.reset(seed=3)
    limit = env.spec.max_episode_steps
    infos = _run(env, place_vehicle, hover_action, [0.2] * (limit - 20) + [0.01] * 20)
    env.close()
    last = infos[-1]
    assert last["truncated"] and not last["terminated"] and len(infos) == limit
    assert last["within_tolerance"] and not last["is_success"]


def test_zero_hold_time_succeeds_on_the_first_step_within(calm, place_vehicle, hover_action):
    env = calm(hold_time=0.0)
    infos = _run(env, place_vehicle, hover_action, [0.2, 0.2, 0.01])
    assert [i["is_success"] for i in infos] == [False, False, True]
    assert infos[-1]["terminated"] and infos[-1]["termination_reason"] == "success"


def test_success_stays_until_the_episode_fails(calm, place_vehicle, hover_action):
    env = calm(hold_time=0.0, terminate_on_success=False)
    infos = _run(env, place_vehicle, hover_action, [0.01, 0.2, 0.2])
    assert [i["is_success"] for i in infos] == [True, True, True]  # left the ball: still succeeded
    assert [i["within_tolerance"] for i in infos] == [True, False, False]
    assert not any(i["terminated"] for i in infos)
    # Then the end-effector is pushed into the flower: the episode fails, and is no success.
    infos = _run(env, place_vehicle, hover_action, [-env.unwrapped.standoff - 0.002])
    assert infos[-1]["flower_contact"] and infos[-1]["terminated"]
    assert not infos[-1]["is_success"] and not infos[-1]["success_held"]


def test_sb3_evaluate_policy_counts_episode_success(calm, place_vehicle, hover_action):
    """SB3's success buffer reads info["is_success"] at the episode's last step."""
    from stable_baselines3.common.evaluation import evaluate_policy

    successes: list[bool] = []

    def callback(locals_, globals_):
        if locals_["done"]:
            successes.append(bool(locals_["info"].get("is_success")))

    env = gym.make("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0, hold_time=0.0)

    class Teleporter:
        """Puts the end-effector 1 cm from the target every step (then holds hover)."""

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            _put_ee(env, place_vehicle, 0.01)
            return hover_action[None], state

    from stable_baselines3.common.vec_env import DummyVecEnv

    vec = DummyVecEnv([lambda: env])
    vec.seed(5)
    evaluate_policy(Teleporter(), vec, n_eval_episodes=2, callback=callback, warn=False)
    vec.close()
    assert successes == [True, True]


def test_ee_error_and_clearance_reported_every_step(calm, hover_action):
    env = calm()
    for _ in range(3):
        *_, info = env.step(hover_action)
        target_gap = float(np.linalg.norm(info["ee_pos"] - info["target_pos"]))
        assert info["ee_error"] == pytest.approx(target_gap)
        assert isinstance(info["ee_clearance"], float) and info["ee_clearance"] > 0.0
        assert isinstance(info["within_tolerance"], bool)
