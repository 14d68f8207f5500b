"""obs_mode="rgbd": the state vector carries no target; the target must be perceived.

The expectation is built from the scene, not from the env's own field table
(skygrip_env/observation.py): two episodes whose flowers (and so targets) differ, with
the vehicle put in exactly the same state, must give the same ``obs["state"]``.
The same procedure in ``obs_mode="state"`` (which does observe the target) is the
control: there the two observations differ, so the comparison can see a target.
"""

from __future__ import annotations

import numpy as np
import pytest

from skygrip_env import ENV_IDS, TASK_IDS, FlowerPose

CALM = {"wind_speed": 0.0, "gust_std": 0.0}  # no per-episode wind: the physics is the same
SEEDS = (0, 1)
# Tasks whose target is drawn per episode (Hover's is the fixed point tasks.HOVER_TARGET).
RANDOM_TARGET_IDS = ("SkyGrip-Approach-v0", "SkyGrip-Align-v0")


def _stands(env) -> np.ndarray:
    """World (x, y) of every flower stand (the targets and the distractors)."""
    model, data = env.unwrapped.model, env.unwrapped.data
    return np.array([data.mocap_pos[model.body(b).mocapid[0]][:2]
                     for b in range(model.nbody) if model.body(b).name.endswith("_base")])


def _same_vehicle_two_scenes(env, spot, place_vehicle, hover_action):
    """For each seed: reset, put the vehicle at ``spot`` (level, at rest), take one hover step."""
    runs = []
    for seed in SEEDS:
        _, reset_info = env.reset(seed=seed)
        assert np.linalg.norm(_stands(env) - spot[:2], axis=1).min() > 0.5  # clear of every flower
        place_vehicle(env, spot)
        obs, _, terminated, truncated, info = env.step(hover_action)
        assert not (terminated or truncated) and not info["flower_contact"]
        np.testing.assert_array_equal(info["target_pos"], reset_info["target_pos"])
        runs.append((obs, info))
    return runs


def _spot(env, clear_spot) -> np.ndarray:
    """A floor point clear of the flowers of both seeds, 1.5 m up."""
    candidates = []
    for seed in SEEDS:
        env.reset(seed=seed)
        candidates.append(clear_spot(env))
    for xy in candidates:
        env.reset(seed=SEEDS[0])
        first = np.linalg.norm(_stands(env) - xy, axis=1).min()
        env.reset(seed=SEEDS[1])
        if min(first, np.linalg.norm(_stands(env) - xy, axis=1).min()) > 0.5:
            return np.array([xy[0], xy[1], 1.5])
    raise AssertionError(f"no spot clear of the flowers of seeds {SEEDS}")


def test_random_target_ids_are_envs():
    assert set(RANDOM_TARGET_IDS) <= set(ENV_IDS)


@pytest.mark.parametrize("env_id", RANDOM_TARGET_IDS)
def test_rgbd_state_is_the_same_for_different_targets(env_id, make_env, place_vehicle, clear_spot,
                                                      hover_action):
    env = make_env(env_id, obs_mode="rgbd", **CALM)
    spot = _spot(env, clear_spot)
    (obs_a, info_a), (obs_b, info_b) = _same_vehicle_two_scenes(env, spot, place_vehicle, hover_action)
    # The scenes differ: another flower, another target, another view.
    assert np.linalg.norm(info_a["target_pos"] - info_b["target_pos"]) > 0.1
    # The vehicle does not: the same pose, velocity, arm and end-effector.
    for key in ("uav_pos", "uav_quat", "arm_q", "ee_pos"):
        np.testing.assert_array_equal(info_a[key], info_b[key], err_msg=key)
    # So the state observation is identical: nothing in it depends on the target.
    np.testing.assert_array_equal(obs_a["state"], obs_b["state"])
    # And no entry of it is a coordinate of the target, of target - ee or of the flower's facing.
    for obs, info in ((obs_a, info_a), (obs_b, info_b)):
        state = obs["state"].astype(np.float64)
        leaks = {"target_pos": info["target_pos"], "target - ee": info["target_pos"] - info["ee_pos"],
                 "target_normal": info["target_normal"]}
        for name, values in leaks.items():
            values = values[np.abs(values) > 1e-3]  # a zero coordinate would match any zero entry
            close = np.isclose(state[:, None], values[None, :], rtol=0.0, atol=1e-5)
            assert not close.any(), (name, np.argwhere(close).tolist())


@pytest.mark.parametrize("env_id", RANDOM_TARGET_IDS)
def test_state_mode_control_sees_the_target(env_id, make_env, place_vehicle, clear_spot, hover_action):
    """The same comparison in obs_mode="state" tells the two targets apart (the test can fail)."""
    env = make_env(env_id, obs_mode="state", **CALM)
    spot = _spot(env, clear_spot)
    (obs_a, info_a), (obs_b, info_b) = _same_vehicle_two_scenes(env, spot, place_vehicle, hover_action)
    np.testing.assert_array_equal(info_a["ee_pos"], info_b["ee_pos"])
    assert not np.array_equal(obs_a, obs_b)
    for obs, info in ((obs_a, info_a), (obs_b, info_b)):
        rel = (info["target_pos"] - info["ee_pos"]).astype(np.float32)
        assert np.isclose(obs[:, None], rel[None, :], rtol=0.0, atol=1e-5).any(axis=0).all()


@pytest.mark.parametrize("env_id", TASK_IDS)  # the mission: tests/test_mission.py
def test_moving_the_flower_leaves_the_rgbd_state_unchanged(env_id, make_env, place_vehicle, clear_spot,
                                                           hover_action):
    """Within one episode: moving only the flower's bodies and the target changes the image, not the state."""
    envs = [make_env(env_id, obs_mode="rgbd", **CALM) for _ in range(2)]
    observations = []
    for k, env in enumerate(envs):
        env.reset(seed=SEEDS[0])
        spot = np.array([*clear_spot(env), 1.5])
        place_vehicle(env, spot)
        raw = env.unwrapped
        if k == 1:  # shift flower 0 (every mocap body of it) and the target by 0.3 m sideways
            shift = np.array([0.3, -0.2, 0.1])
            flower = raw.flowers[0]
            raw.place_flower(0, FlowerPose(flower.disc_center + shift, flower.yaw, flower.head_radius))
            raw.set_target(raw.ground_truth_info()["target_pos"] + shift)
        observations.append(env.step(hover_action))
    (obs_a, _, _, _, info_a), (obs_b, _, _, _, info_b) = observations
    np.testing.assert_allclose(info_b["target_pos"] - info_a["target_pos"], [0.3, -0.2, 0.1], atol=1e-12)
    assert info_a["ee_error"] != info_b["ee_error"]
    assert not (info_a["flower_contact"] or info_b["flower_contact"])
    np.testing.assert_array_equal(obs_a["state"], obs_b["state"])
