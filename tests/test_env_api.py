"""Gymnasium API of every SkyGrip env: checkers, determinism, info, rewards, vector envs, docs."""

from __future__ import annotations

import ast
import inspect
import pickle
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from skygrip_env import ENV_IDS, TASK_IDS, robot_spec, state_layout, supported_obs_modes
from skygrip_env import OBS_MODES as ENV_OBS_MODES

OBS_MODES = ("state", "rgbd", "goal")
#: Every (env id, obs mode) pair an env supports (a mission has no "goal" mode).
ENV_OBS = [(env_id, mode) for env_id in ENV_IDS for mode in supported_obs_modes(env_id)]
INFO_KEYS = ("is_success", "ee_error", "ee_pos", "target_pos", "uav_pos", "uav_quat",
             "flower_contact", "termination_reason")
DENSE_TERMS = {"reward_distance", "reward_precision", "reward_fine", "reward_approach", "reward_action_rate",
               "reward_tilt", "reward_clearance", "reward_facing", "reward_closing", "reward_failure",
               "reward_success"}
# stable-baselines3 takes every 3-D Box for an image; metric float32 depth is not one, by design.
SB3_DEPTH_WARNINGS = ("observation depth is an image but its `dtype` is (float32)",
                      "observation space depth is an image but the upper and lower bounds")


def _warnings_of(check, env) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check(env)
    return [str(w.message) for w in caught]


def _arrays(obs) -> list[np.ndarray]:
    return list(obs.values()) if isinstance(obs, dict) else [obs]


def _state(obs) -> np.ndarray:
    if isinstance(obs, dict):
        return obs["state"] if "state" in obs else obs["observation"]
    return obs


def _near_hover_actions(seed: int, n: int, scale: float = 0.3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    actions = scale * rng.uniform(-1.0, 1.0, (n, 6))
    actions[:, 0] += robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
    return actions.astype(np.float32)


def _rollout(env, seed: int, actions: np.ndarray) -> list:
    obs, info = env.reset(seed=seed)
    trace = [(obs, 0.0, info["ee_pos"])]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, info["ee_pos"]))
        if terminated or truncated:
            break
    return trace


def _assert_same_trace(trace_a: list, trace_b: list) -> None:
    assert len(trace_a) == len(trace_b)
    for t, ((obs_a, r_a, ee_a), (obs_b, r_b, ee_b)) in enumerate(zip(trace_a, trace_b, strict=True)):
        for a, b in zip(_arrays(obs_a), _arrays(obs_b), strict=True):
            np.testing.assert_array_equal(a, b, err_msg=f"step {t}")
        assert r_a == r_b, f"step {t}"
        np.testing.assert_array_equal(ee_a, ee_b, err_msg=f"step {t}")


def test_obs_modes_are_the_documented_ones():
    assert tuple(ENV_OBS_MODES) == OBS_MODES


# --------------------------------------------------------------------------- checkers
@pytest.mark.parametrize(("env_id", "obs_mode"), ENV_OBS)
def test_gymnasium_env_checker_passes_without_warnings(env_id, obs_mode, make_env):
    env = make_env(env_id, obs_mode=obs_mode)
    assert _warnings_of(gym_check_env, env.unwrapped) == []


@pytest.mark.parametrize(("env_id", "obs_mode"), ENV_OBS)
def test_sb3_env_checker_passes(env_id, obs_mode, make_env):
    env = make_env(env_id, obs_mode=obs_mode)
    messages = _warnings_of(sb3_check_env, env.unwrapped)
    allowed = SB3_DEPTH_WARNINGS if obs_mode == "rgbd" else ()
    unexpected = [m for m in messages if not any(a in m for a in allowed)]
    assert unexpected == []


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_compute_reward_only_in_goal_mode(env_id, make_env):
    # SB3 takes any env with compute_reward for a goal env and then demands a Dict observation.
    for obs_mode in supported_obs_modes(env_id):
        env = make_env(env_id, obs_mode=obs_mode)
        assert hasattr(env.unwrapped, "compute_reward") == (obs_mode == "goal")


# --------------------------------------------------------------------------- determinism
@pytest.mark.parametrize(("env_id", "obs_mode"), ENV_OBS)
def test_same_seed_same_actions_same_trajectory(env_id, obs_mode, make_env):
    actions = _near_hover_actions(seed=7, n=12)
    env_a, env_b = make_env(env_id, obs_mode=obs_mode), make_env(env_id, obs_mode=obs_mode)
    first = _rollout(env_a, 3, actions)
    _assert_same_trace(first, _rollout(env_b, 3, actions))
    # Re-seeding a used env replays it too (nothing leaks from the previous episode).
    _rollout(env_a, 11, actions[::-1])
    _assert_same_trace(first, _rollout(env_a, 3, actions))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_different_seeds_give_different_starts(env_id, make_env):
    env = make_env(env_id)
    starts = [env.reset(seed=seed)[0] for seed in range(5)]
    for i in range(len(starts)):
        for j in range(i):
            assert not np.array_equal(starts[i], starts[j]), f"seeds {i} and {j}"


@pytest.mark.parametrize(("env_id", "obs_mode"), ENV_OBS)
def test_observations_never_share_memory(env_id, obs_mode, make_env):
    env = make_env(env_id, obs_mode=obs_mode)
    obs, info = env.reset(seed=0)
    previous: list[np.ndarray] = []
    for action in _near_hover_actions(seed=1, n=6):
        current = _arrays(obs) + [v for v in info.values() if isinstance(v, np.ndarray)]
        for i, a in enumerate(current):
            for b in current[:i] + previous:
                assert not np.shares_memory(a, b)
        previous = current
        obs, _, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)


@pytest.mark.parametrize(("env_id", "obs_mode"), ENV_OBS)
def test_no_observation_entry_that_should_move_stays_constant(env_id, obs_mode, make_env):
    env = make_env(env_id, obs_mode=obs_mode)
    obs, _ = env.reset(seed=0)
    trace = [obs]
    for action in _near_hover_actions(seed=2, n=25, scale=0.6):
        obs, _, terminated, truncated, _ = env.step(action)
        trace.append(obs)
        if terminated or truncated:
            break
    assert len(trace) > 5
    states = np.array([_state(o) for o in trace])
    constant = {"target_normal"}  # the flower does not turn within an episode
    for name, index in state_layout(obs_mode).fields().items():
        for k in range(index.start, index.stop):
            moved = np.ptp(states[:, k]) > 0.0
            assert moved != (name in constant), f"{name}[{k - index.start}] moved={moved}"
    if obs_mode == "rgbd":
        for key in ("rgb", "depth"):
            assert any(not np.array_equal(o[key], trace[0][key]) for o in trace[1:]), key
    if obs_mode == "goal":
        assert np.ptp([o["achieved_goal"] for o in trace], axis=0).min() > 0.0
        assert np.ptp([o["desired_goal"] for o in trace], axis=0).max() == 0.0


# --------------------------------------------------------------------------- info & rewards
def _check_info(info: dict, where: str) -> None:
    missing = [k for k in INFO_KEYS if k not in info]
    assert not missing, f"{where}: missing {missing}"
    assert type(info["is_success"]) is bool, where
    assert type(info["flower_contact"]) is bool, where
    assert info["termination_reason"] is None or isinstance(info["termination_reason"], str), where
    for key, shape in (("ee_pos", (3,)), ("target_pos", (3,)), ("uav_pos", (3,)), ("uav_quat", (4,))):
        value = np.asarray(info[key])
        assert value.shape == shape and np.all(np.isfinite(value)), f"{where}: {key}"
    assert np.linalg.norm(info["uav_quat"]) == pytest.approx(1.0, abs=1e-9), where
    error = np.linalg.norm(np.asarray(info["ee_pos"]) - info["target_pos"])
    assert info["ee_error"] == pytest.approx(error, abs=1e-12), where


@pytest.mark.parametrize(("env_id", "obs_mode"), ENV_OBS)
def test_info_carries_every_documented_key(env_id, obs_mode, make_env):
    env = make_env(env_id, obs_mode=obs_mode)
    _, info = env.reset(seed=0)
    _check_info(info, "reset")
    assert info["termination_reason"] is None and not info["flower_contact"]
    for t, action in enumerate(_near_hover_actions(seed=3, n=40, scale=1.0)):
        _, _, terminated, truncated, info = env.step(action)
        _check_info(info, f"step {t}")
        assert terminated == (info["termination_reason"] is not None), f"step {t}"
        if terminated or truncated:
            break


@pytest.mark.parametrize("reward_type", ["dense", "sparse"])
@pytest.mark.parametrize("env_id", TASK_IDS)  # the mission: tests/test_mission.py
def test_reward_terms_sum_to_reward(env_id, reward_type, make_env, place_vehicle, clear_spot):
    env = make_env(env_id, reward_type=reward_type)
    env.reset(seed=0)
    expected = DENSE_TERMS if reward_type == "dense" else {"reward_sparse"}
    actions = list(_near_hover_actions(seed=4, n=15))
    for t in range(len(actions) + 1):
        if t == len(actions):  # end on a failure, so the failure term is exercised too
            place_vehicle(env, (*clear_spot(env), 0.2))  # the arm in the floor
        _, reward, terminated, _, info = env.step(actions[min(t, len(actions) - 1)])
        terms = {k: v for k, v in info.items() if k.startswith("reward_")}
        assert set(terms) == expected
        assert all(type(v) is float for v in terms.values())
        assert sum(terms.values()) == pytest.approx(reward, abs=1e-12)
        if reward_type == "sparse":
            assert reward == (0.0 if info["is_success"] else -1.0)
        if terminated:
            break
    assert info["termination_reason"] == "crash"
    if reward_type == "dense":
        assert info["reward_failure"] == -10.0


@pytest.mark.parametrize("env_id", TASK_IDS)  # the mission: tests/test_mission.py
def test_dense_reward_terms_follow_the_documented_formulas(env_id, make_env, place_vehicle):
    env = make_env(env_id, wind_speed=0.0, gust_std=0.0)
    obs, _ = env.reset(seed=0)
    tilt = np.radians(20.0)
    place_vehicle(env, (0.0, 0.0, 1.5), (np.cos(tilt / 2), np.sin(tilt / 2), 0.0, 0.0))
    previous = obs[state_layout("state").prev_action]
    action = _near_hover_actions(seed=9, n=1, scale=0.5)[0]
    _, _, _, _, info = env.step(action)
    error = info["ee_error"]
    assert info["reward_distance"] == pytest.approx(1.0 - np.tanh(error / 0.3), rel=1e-9)
    assert info["reward_precision"] == pytest.approx(0.5 * np.exp(-(error / 0.05) ** 2), rel=1e-9)
    assert info["reward_fine"] == pytest.approx(0.5 * np.exp(-(error / 0.01) ** 2), rel=1e-9, abs=1e-300)
    assert info["reward_action_rate"] == pytest.approx(
        -0.02 * np.sum((np.clip(action, -1, 1) - previous) ** 2), rel=1e-5)
    up_z = quat_z_of(info["uav_quat"])
    assert info["reward_tilt"] == pytest.approx(-0.1 * (1.0 - up_z), rel=1e-6)
    assert info["reward_tilt"] < -0.1 * (1.0 - np.cos(np.radians(15.0)))  # still tilted


def quat_z_of(q) -> float:
    """World z component of the body z axis of a quaternion wxyz: cos(tilt)."""
    w, x, y, _ = q
    return 1.0 - 2.0 * (x * x + y * y)


@pytest.mark.parametrize("reward_type", ["dense", "sparse"])
@pytest.mark.parametrize("env_id", TASK_IDS)
def test_compute_reward_reproduces_step_reward(env_id, reward_type, make_env):
    env = make_env(env_id, obs_mode="goal", reward_type=reward_type)
    obs, _ = env.reset(seed=0)
    achieved, desired, infos, rewards = [], [], [], []
    for action in _near_hover_actions(seed=5, n=20):
        obs, reward, terminated, truncated, info = env.step(action)
        single = env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        assert float(single) == reward
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(reward)
        if terminated or truncated:
            break
    # As HER passes them: stacked goals and an object array of info dicts.
    batch = env.unwrapped.compute_reward(np.array(achieved), np.array(desired), np.array(infos))
    assert batch.shape == (len(rewards),)
    np.testing.assert_array_equal(batch, rewards)
    # Relabelled with the achieved goal, the goal terms are at their best.
    relabelled = env.unwrapped.compute_reward(np.array(achieved), np.array(achieved), np.array(infos))
    assert np.all(relabelled >= batch)
    if reward_type == "sparse":
        np.testing.assert_array_equal(relabelled, 0.0)


def test_zero_hold_time_never_succeeds_off_target(make_env, hover_action):
    env = make_env("SkyGrip-Align-v0", hold_time=0.0, success_threshold=0.001)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(hover_action)
    assert not info["is_success"]
    assert not info["success_held"] and not terminated and info["termination_reason"] is None


@pytest.mark.parametrize("env_id", TASK_IDS)  # the mission: tests/test_mission.py
def test_success_terminates_after_hold(env_id, make_env, place_vehicle, hover_action):
    env = make_env(env_id, hold_time=0.0, success_threshold=0.05, wind_speed=0.0, gust_std=0.0)
    _, info = env.reset(seed=0)
    target, normal = info["target_pos"], info["target_normal"]
    yaw = np.arctan2(-normal[1], -normal[0])
    quat = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    place_vehicle(env, target - R @ robot_spec.arm_forward_kinematics(np.zeros(2)), quat)
    _, reward, terminated, _, info = env.step(hover_action)
    assert info["is_success"] and info["success_held"] and terminated
    assert info["termination_reason"] == "success"
    # Ending the episode by success is worth a perfect hold for the steps left.
    steps_left = env.spec.max_episode_steps - 1
    assert info["reward_success"] == pytest.approx(2.0 * steps_left)
    assert reward > 2.0 * steps_left


# --------------------------------------------------------------------------- vector envs, pickling
@pytest.mark.slow
@pytest.mark.parametrize("obs_mode", ["state", "rgbd"])
def test_async_vector_env(obs_mode):
    env = gym.make(ENV_IDS[0], obs_mode=obs_mode)
    assert not env.unwrapped.camera_started  # no GL context before the first render
    env.close()
    # "spawn": a forked worker inherits this process's EGL state (earlier tests rendered) and hangs.
    envs = gym.make_vec("SkyGrip-Align-v0", num_envs=2, vectorization_mode="async",
                        vector_kwargs={"context": "spawn"}, obs_mode=obs_mode)
    try:
        obs, _ = envs.reset(seed=0)
        envs.action_space.seed(0)
        for _ in range(3):
            obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
        assert reward.shape == (2,) and terminated.shape == (2,)
        if obs_mode == "rgbd":
            assert obs["rgb"].shape == (2, 120, 160, 3) and obs["rgb"].dtype == np.uint8
            assert obs["depth"].shape == (2, 120, 160, 1) and obs["depth"].dtype == np.float32
            assert not np.array_equal(obs["rgb"][0], obs["rgb"][1])  # seeds 0 and 1
        else:
            assert obs.shape == (2, 32) and obs.dtype == np.float32
        assert envs.observation_space.contains(obs)
    finally:
        envs.close()


@pytest.mark.parametrize(("env_id", "obs_mode"), ENV_OBS)
def test_pickle_round_trip(env_id, obs_mode, make_env, hover_action):
    env = make_env(env_id, obs_mode=obs_mode, wind_speed=1.0)
    env.reset(seed=0)
    env.step(hover_action)  # with a live renderer in rgbd mode
    clone = pickle.loads(pickle.dumps(env))
    try:
        assert clone.unwrapped.obs_mode == obs_mode
        assert clone.unwrapped.wind_speed == 1.0
        _assert_same_trace(_rollout(env, 4, hover_action[None]), _rollout(clone, 4, hover_action[None]))
    finally:
        clone.close()


# --------------------------------------------------------------------------- documentation
def _env_class(env_id: str):
    return gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)


def _section(doc: str, title: str) -> str:
    match = re.search(rf"^\s*## {title}\s*$(.*?)(?=^\s*## |\Z)", doc, re.M | re.S)
    assert match, f"no '## {title}' section"
    return match.group(1)


def _table_rows(section: str) -> list[list[str]]:
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in section.splitlines() if line.strip().startswith("|")]
    return [r for r in rows[1:] if not set("".join(r)) <= set("-: ")]  # drop header and rule


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_docstring_has_gymnasium_v5_sections(env_id):
    doc = _env_class(env_id).__doc__
    for title in ("Description", "Action space", "Observation space", "Rewards", "Starting state",
                  "Episode end", "Arguments", "Version history"):
        _section(doc, title)
    steps = gym.spec(env_id).max_episode_steps
    if steps is None:  # the mission truncates itself; its docstring says when
        assert "Truncated by the env itself" in doc
    else:
        assert f"``max_episode_steps`` = {steps}" in doc


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_docstring_argument_table_matches_signature(env_id):
    cls = _env_class(env_id)
    params = {name: p for name, p in inspect.signature(cls.__init__).parameters.items()
              if name != "self" and p.kind is not p.VAR_KEYWORD}
    rows = {row[0]: row[1] for row in _table_rows(_section(cls.__doc__, "Arguments"))}
    assert set(rows) == set(params)
    for name, param in params.items():
        default = param.default
        if default is None and name in cls.task_defaults:  # resolved per task
            default = cls.task_defaults[name]
        assert ast.literal_eval(rows[name]) == default, name


@pytest.mark.parametrize("env_id", TASK_IDS)  # the mission: tests/test_mission.py
def test_docstring_observation_table_matches_space(env_id, make_env):
    doc = _env_class(env_id).__doc__
    space = make_env(env_id).observation_space
    rows = _table_rows(_section(doc, "Observation space"))
    covered = []
    for index, _, low, high, _ in rows:
        first, _, last = index.partition("-")
        span = slice(int(first), int(last or first) + 1)
        covered += range(span.start, span.stop)
        np.testing.assert_allclose(space.low[span], float(low), err_msg=index)
        np.testing.assert_allclose(space.high[span], float(high), err_msg=index)
    assert covered == list(range(space.shape[0]))
    assert f"``Box(float32, ({space.shape[0]},))``" in doc
    hover = robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
    assert f"a[0] = {hover:.3f} ({robot_spec.HOVER_THRUST:.2f} N)" in doc


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_ending_the_episode_early_never_pays(env_id, make_env, hover_action):
    """Dense reward: diving into the floor earns less than loitering until truncation."""
    def episode_return(action) -> float:
        env = make_env(env_id, wind_speed=0.0, gust_std=0.0)
        env.reset(seed=0)
        total = 0.0
        while True:
            _, reward, terminated, truncated, _ = env.step(action)
            total += reward
            if terminated or truncated:
                return total

    dive = hover_action.copy()
    dive[0] = -1.0  # zero thrust: falls and crashes within a second
    assert episode_return(dive) < episode_return(hover_action)


@pytest.mark.slow
def test_async_vector_env_forked_after_rendering_raises_instead_of_hanging():
    """Forked workers of a process that rendered cannot make an EGL context: a clear error, no hang."""
    parent = gym.make("SkyGrip-Align-v0", obs_mode="rgbd")
    parent.reset(seed=0)  # renders: this process now has a GL context
    parent.close()
    envs = gym.make_vec("SkyGrip-Align-v0", num_envs=2, vectorization_mode="async",
                        vector_kwargs={"context": "fork"}, obs_mode="rgbd")
    try:
        with pytest.raises(Exception, match="spawn") as raised:
            envs.reset(seed=0)
        assert "forked" in str(raised.value)
    finally:
        envs.close(terminate=True)
