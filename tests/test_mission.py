"""SkyGrip-Pollinate-v0: the farm, per-flower holds, observations, rewards, routes and the mission expert."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import skygrip_env
from skygrip_agents.mission import MissionExpert, MissionSettings, RouteFollower, plan_route
from skygrip_agents.perception import ClassicalDetector
from skygrip_env import ConfigError, facing_yaw, standoff_uav_pos, yaw_quat
from skygrip_env import farm_layout as farm

ID = "SkyGrip-Pollinate-v0"
CALM = {"wind_speed": 0.0, "gust_std": 0.0}


def _hover_at_target(env, place_vehicle, index: int) -> None:
    """Teleport the UAV to the standoff that puts the end-effector on target ``index``."""
    pose = env.unwrapped.flowers[index]
    normal = pose.normal
    target = skygrip_env.pollination_point(pose.disc_center, normal) + env.unwrapped.standoff * normal
    yaw = facing_yaw(normal)
    place_vehicle(env, standoff_uav_pos(target, yaw), yaw_quat(yaw))


# --------------------------------------------------------------------------- env
def test_registered_with_its_own_time_limit(make_env, hover_action):
    assert ID in skygrip_env.ENV_IDS and ID in skygrip_env.MISSION_IDS
    assert gym.spec(ID).max_episode_steps is None
    env = make_env(ID, num_flowers=1, time_per_flower=5.0, **CALM)
    env.reset(seed=0)
    limit = int(round((20.0 + 5.0) / env.unwrapped.control_dt))
    for step in range(1, limit + 1):
        _, _, terminated, truncated, info = env.step(hover_action)
        assert not terminated, info["termination_reason"]
        assert truncated == (step == limit), step
    assert info["mission_time_limit"] == pytest.approx(25.0)


def test_state_slots_list_every_target(make_env):
    env = make_env(ID, num_flowers=3)
    obs, info = env.reset(seed=4)
    assert obs.shape == (96,) and env.observation_space.contains(obs)
    slots = obs[32:].reshape(8, 8)
    ee, targets = info["ee_pos"], info["flower_targets"]
    np.testing.assert_allclose(slots[:3, 0:3], targets - ee, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(slots[:3, 3:6], axis=1), 1.0, atol=1e-6)
    assert slots[:3, 7].tolist() == [1.0] * 3 and slots[:3, 6].tolist() == [0.0] * 3
    assert not slots[3:].any()  # padding
    # The one-flower fields hold the current target: the nearest flower from the end-effector.
    nearest = int(np.argmin(np.linalg.norm(targets - ee, axis=1)))
    np.testing.assert_allclose(info["target_pos"], targets[nearest])
    np.testing.assert_allclose(obs[26:29], targets[nearest] - ee, atol=1e-5)


def test_pollinating_each_flower_then_the_mission(make_env, place_vehicle, hover_action):
    env = make_env(ID, num_flowers=2, hold_time=0.1, **CALM)
    env.reset(seed=1)
    raw = env.unwrapped
    first = 1
    _hover_at_target(env, place_vehicle, first)
    for _ in range(20):
        obs, reward, terminated, _, info = env.step(hover_action)
        if info["flowers_done"]:
            break
    assert info["flower_done"].tolist() == [False, True] and info["pollinated_order"] == [first]
    assert info["reward_pollination"] == 5.0 and not info["is_success"] and not terminated
    assert obs[32 + 8 * first + 6] == 1.0  # the slot's done flag
    # The current target moved on to the other flower.
    np.testing.assert_allclose(info["target_pos"], info["flower_targets"][0])
    _, _, _, _, info = env.step(hover_action)
    assert info["reward_progress"] == pytest.approx(2.0) and info["reward_pollination"] == 0.0
    # The second flower ends the mission with success.
    _hover_at_target(env, place_vehicle, 0)
    for _ in range(20):
        _, reward, terminated, _, info = env.step(hover_action)
        if terminated:
            break
    assert info["termination_reason"] == "success" and info["is_success"]
    assert info["pollinated_order"] == [1, 0] and info["flowers_done"] == 2
    steps_left = round((info["mission_time_limit"] - info["time"]) / raw.control_dt)
    assert info["reward_success"] == pytest.approx(2.0 * 3 * steps_left)


def test_holding_the_same_flower_does_not_count_twice(make_env, place_vehicle, hover_action):
    env = make_env(ID, num_flowers=2, hold_time=0.1, **CALM)
    env.reset(seed=2)
    _hover_at_target(env, place_vehicle, 0)
    for _ in range(60):
        _, _, terminated, _, info = env.step(hover_action)
        assert not terminated, info["termination_reason"]
    assert info["flowers_done"] == 1 and info["pollinated_order"] == [0] and not info["is_success"]


def test_sparse_reward_counts_flowers_left(make_env, place_vehicle, hover_action):
    env = make_env(ID, num_flowers=2, hold_time=0.1, reward_type="sparse", **CALM)
    env.reset(seed=1)
    _, reward, _, _, _ = env.step(hover_action)
    assert reward == -1.0
    _hover_at_target(env, place_vehicle, 0)
    for _ in range(20):
        _, reward, _, _, info = env.step(hover_action)
        if info["flowers_done"]:
            break
    assert reward == -0.5


def test_benches_are_obstacles(make_env, place_vehicle, hover_action):
    env = make_env(ID, **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.6, farm.BENCH_CENTERS_Y[0], 0.95))  # the arm's tip in the upper tier
    _, _, terminated, _, info = env.step(hover_action)
    assert terminated and info["termination_reason"] == "crash"


def test_random_layout_has_no_benches_and_spaced_flowers(make_env, place_vehicle, hover_action):
    env = make_env(ID, layout="random", num_flowers=5, num_distractors=1, **CALM)
    env.reset(seed=3)
    raw = env.unwrapped
    centres = np.array([f.disc_center for f in raw.flowers])
    gaps = np.linalg.norm(centres[:, None, :2] - centres[None, :, :2], axis=-1) + np.eye(len(centres)) * 9
    assert gaps.min() >= 1.2 - 1e-9
    assert np.linalg.norm(centres[:, :2] - farm.HOME_PAD[:2], axis=1).min() >= farm.HOME_CLEARANCE
    spot = np.array([0.6, farm.BENCH_CENTERS_Y[0], 0.95])  # in the farm, inside the upper tier
    assert np.linalg.norm(centres[:, :2] - spot[:2], axis=1).min() > 0.6  # no flower there in this episode
    place_vehicle(env, spot)
    _, _, terminated, _, info = env.step(hover_action)
    assert not terminated, info["termination_reason"]


def test_farm_flowers_stand_on_slots_facing_their_aisle(make_env):
    env = make_env(ID, num_flowers=8, num_distractors=8)
    for seed in range(3):
        env.reset(seed=seed)
        for flower in env.unwrapped.flowers:
            point = flower.disc_center + 0.006 * flower.normal
            assert farm.slot_error(point, flower.normal) < 0.02
            assert not farm.inside_bench(flower.disc_center)


def test_same_seed_same_episode_and_pickle(make_env):
    env_a, env_b = make_env(ID), make_env(ID)
    obs_a, _ = env_a.reset(seed=11)
    obs_b, _ = env_b.reset(seed=11)
    np.testing.assert_array_equal(obs_a, obs_b)
    rng = np.random.default_rng(0)
    for _ in range(10):
        action = rng.uniform(-0.3, 0.3, 6).astype(np.float32)
        np.testing.assert_array_equal(env_a.step(action)[0], env_b.step(action)[0])
    clone = pickle.loads(pickle.dumps(env_a.unwrapped))
    assert (clone.layout, clone.num_flowers, clone.num_distractors) == ("farm", 4, 2)
    clone.close()


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"layout": "maze"}, "layout"),
    ({"num_flowers": 9}, "num_flowers"),
    ({"num_flowers": 0}, "num_flowers"),
    ({"num_distractors": -1}, "num_distractors"),
    ({"time_per_flower": 1.0}, "time_per_flower"),
    ({"obs_mode": "goal"}, "obs_mode"),
    ({"wind_sped": 1.0}, "wind_sped"),
])
def test_bad_arguments_name_the_parameter(kwargs, name):
    with pytest.raises(ConfigError, match=name):
        gym.make(ID, **kwargs)


def test_buds_are_not_detected_as_flowers(make_env, place_vehicle, hover_action):
    """The classical detector sees the target sunflower and not the green bud (same shape)."""
    detector = ClassicalDetector()
    env = make_env(ID, obs_mode="rgbd", num_flowers=1, num_distractors=1, **CALM)
    env.reset(seed=5)
    counts = []
    for flower in env.unwrapped.flowers:  # [target, bud]
        n = flower.normal
        eye = flower.disc_center + 0.7 * n
        yaw = facing_yaw(n)
        # The camera sits at the arm's tip, 0.29 m below the body.
        place_vehicle(env, eye + np.array([0.0, 0.0, 0.29]), yaw_quat(yaw))
        obs, *_ = env.step(hover_action)
        counts.append(len(detector.detect(obs["rgb"])))
    assert counts[0] >= 1 and counts[1] == 0, counts


# --------------------------------------------------------------------------- routes
def _segments_clear_of_benches(points, margin=0.25, samples=40) -> bool:
    """Whether the body and the arm's tip (0.33 m below it) stay ``margin`` off every bench."""
    tip = np.array([0.0, 0.0, 0.33])
    for a, b in zip(points[:-1], points[1:], strict=True):
        for t in np.linspace(0.0, 1.0, samples):
            p = a + t * (b - a)
            if farm.inside_bench(p, margin) or farm.inside_bench(p - tip, margin):
                return False
    return True


def test_farm_route_goes_around_the_benches():
    start = np.array([0.3, -2.05, 1.2])  # south outer aisle
    goal = np.array([-0.4, 1.8, 1.5])  # north outer aisle
    route = plan_route(start, goal, "farm")
    points = [start, *route]
    assert _segments_clear_of_benches(points)
    assert np.allclose(route[-1], goal)
    # Around an end corridor: some waypoint lies past the benches' ends.
    assert max(abs(p[0]) for p in route) >= farm.BENCH_HALF_LENGTH + 0.5
    # The straight line would cross both benches.
    assert not _segments_clear_of_benches([start, goal])


def test_route_in_the_same_aisle_is_direct():
    start, goal = np.array([-1.0, 0.3, 1.2]), np.array([1.0, -0.3, 1.2])
    route = plan_route(start, goal, "farm")
    assert len(route) <= 3 and all(abs(p[1]) <= 0.3 + 1e-9 for p in route)


def test_random_route_flies_above_the_flowers():
    route = plan_route(np.array([-2.0, 0.0, 1.1]), np.array([1.0, 1.0, 1.4]), "random", cruise_altitude=2.3)
    assert [round(p[2], 6) for p in route[:2]] == [2.3, 2.3] and route[-1][2] == pytest.approx(1.4)


def test_route_follower_reaches_the_end_and_respects_its_lead():
    start = np.zeros(3)
    follower = RouteFollower(start, [np.array([1.0, 0.0, 0.0]), np.array([1.0, 1.0, 0.0])], speed=1.0,
                             control_dt=0.02, lead=0.3)
    p = start.copy()
    for _ in range(400):
        ref, _ = follower.reference(p)
        assert np.linalg.norm(ref - p) <= 0.3 + 0.02 + 1e-9
        p = p + 0.5 * (ref - p)  # a UAV that lags behind the reference
    assert follower.finished and np.allclose(ref, [1.0, 1.0, 0.0])


def test_route_bad_inputs():
    with pytest.raises(ConfigError, match="layout"):
        plan_route(np.zeros(3), np.ones(3), "maze")
    with pytest.raises(ConfigError, match="3 numbers"):
        plan_route(np.zeros(2), np.ones(3), "farm")
    with pytest.raises(ConfigError, match="scan_speed"):
        MissionSettings(scan_speed=0.0)


# --------------------------------------------------------------------------- the mission expert
def _fly(env, agent, seed):
    obs, info = env.reset(seed=seed)
    agent.reset(seed)
    min_clearance = math.inf
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        min_clearance = min(min_clearance, info["ee_clearance"])
        if terminated or truncated:
            return info, min_clearance


@pytest.mark.slow
@pytest.mark.parametrize("layout", ["farm", "random"])
def test_mission_expert_pollinates_every_flower_from_state(layout):
    env = gym.make(ID, layout=layout)
    agent = MissionExpert.for_env(env)
    info, clearance = _fly(env, agent, seed=0)
    assert info["termination_reason"] == "success", info["termination_reason"]
    assert info["flowers_done"] == 4 and sorted(info["pollinated_order"]) == [0, 1, 2, 3]
    assert clearance > 0.01
    assert info["time"] < 60.0
    env.close()


@pytest.mark.slow
def test_mission_expert_finds_and_pollinates_flowers_from_the_camera():
    env = gym.make(ID, obs_mode="rgbd", num_flowers=2)
    agent = MissionExpert.for_env(env)
    info, clearance = _fly(env, agent, seed=0)
    assert info["termination_reason"] == "success", info["termination_reason"]
    assert info["flowers_done"] == 2 and clearance > 0.01
    assert agent.done_count >= 1 and len(agent.flowers) >= 2
    env.close()


def test_evaluate_reports_mission_metrics(tmp_path):
    from skygrip_agents import evaluate, save_outputs

    run = evaluate(ID, "expert", episodes=1, seed=0, env_kwargs={"num_flowers": 2})
    summary = run.summary()
    for key in ("mission_success_rate", "mission_success_ci95", "flowers_pollinated_mean",
                "time_per_flower_median_s", "flowers_per_minute_median", "mission_time_median_s"):
        assert key in summary, key
    episode = summary["per_episode"][0]
    assert episode["flowers_pollinated"] == 2 and len(episode["pollination_times_s"]) == 2
    assert summary["mission_success_rate"] == summary["success_rate"] == 1.0
    assert episode["time_per_flower_s"] == pytest.approx(episode["pollination_times_s"][-1] / 2)
    written = save_outputs(run, summary, plot_dir=tmp_path)
    assert (tmp_path / "mission_0.png") in written


def test_the_mission_publishes_its_observation_slots():
    """skygrip_env.mission_layout() names the slots the mission expert reads: one per target flower."""
    from skygrip_env import ConfigError as EnvConfigError
    from skygrip_env import mission_layout, state_layout

    layout = mission_layout()
    env = gym.make("SkyGrip-Pollinate-v0", num_flowers=3)
    obs, info = env.reset(seed=2)
    assert obs.shape == (layout.size,) == env.observation_space.shape
    assert layout.slots_start == state_layout("state").size
    slots = layout.slots(obs)
    assert slots.shape == (layout.max_flowers, layout.slot_size)
    assert list(slots[:, layout.valid]) == [1.0] * 3 + [0.0] * (layout.max_flowers - 3)
    ee = info["ee_pos"]
    np.testing.assert_allclose(ee + slots[:3, layout.target_rel], info["flower_targets"], atol=1e-5)
    assert not slots[:3, layout.done].any()
    with pytest.raises(EnvConfigError, match="only obs_mode='state'"):
        mission_layout("rgbd")
    env.close()
