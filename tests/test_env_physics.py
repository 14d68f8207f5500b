"""Physics and flight stack of every SkyGrip env: mass, thrust, kinematics, inner loops, endings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skygrip_env import ENV_IDS, TASK_IDS, facing_yaw, standoff_uav_pos
from skygrip_env import robot_spec as spec

CALM = {"wind_speed": 0.0, "gust_std": 0.0}
MOTORS_HOVER = 2.0 * (spec.HOVER_THRUST / 4) / spec.ROTOR_MAX_THRUST - 1.0  # motors-mode a[i]


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion wxyz (written here, not taken from the env)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def euler_deg(q) -> np.ndarray:
    """(roll, pitch, yaw) in degrees, Z-Y-X convention, of a quaternion wxyz."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.degrees([roll, pitch, yaw])


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def _free_dofs(env) -> slice:
    model = env.unwrapped.model
    adr = model.jnt_dofadr[model.joint("quadrotor/uav_free/").id]
    return slice(adr, adr + 6)


# --------------------------------------------------------------------------- mass and thrust
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_model_mass_matches_robot_spec(env_id, make_env):
    model = make_env(env_id).unwrapped.model
    root = model.jnt_bodyid[model.joint("quadrotor/uav_free/").id]
    assert model.body_subtreemass[root] == pytest.approx(spec.TOTAL_MASS, rel=0.01)
    assert spec.HOVER_THRUST == pytest.approx(spec.TOTAL_MASS * spec.GRAVITY, rel=1e-12)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_hover_thrust_balances_weight(env_id, make_env, place_vehicle, hover_action):
    env = make_env(env_id, **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5))
    dofs, n = _free_dofs(env), 5
    for _ in range(n):
        env.step(hover_action)
    vertical_acc = env.unwrapped.data.qvel[dofs][2] / (n * env.unwrapped.control_dt)
    assert abs(vertical_acc) < 0.01 * spec.GRAVITY


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_motors_at_hover_thrust_hover(env_id, make_env, place_vehicle):
    env = make_env(env_id, action_mode="motors", **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5))
    action = np.array([MOTORS_HOVER] * 4 + [0.0, 0.0], dtype=np.float32)
    for _ in range(10):  # 0.2 s; open loop, so only briefly
        _, _, terminated, _, info = env.step(action)
        assert not terminated
    data = env.unwrapped.data
    np.testing.assert_allclose(data.ctrl[:4], spec.HOVER_THRUST / 4, rtol=1e-6)
    assert abs(info["uav_pos"][2] - 1.5) < 0.005
    assert abs(data.qvel[_free_dofs(env)][2]) < 0.02


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_zero_thrust_falls_at_g(env_id, make_env, place_vehicle):
    env = make_env(env_id, action_mode="motors", **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 2.5), rotor_thrust=0.0)  # rotors spun down (motor lag)
    action = np.array([-1.0] * 4 + [0.0, 0.0], dtype=np.float32)
    n = 2  # short: drag grows with speed
    for _ in range(n):
        env.step(action)
    vertical_acc = env.unwrapped.data.qvel[_free_dofs(env)][2] / (n * env.unwrapped.control_dt)
    assert vertical_acc == pytest.approx(-spec.GRAVITY, rel=0.01)


# --------------------------------------------------------------------------- kinematics
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_ee_pos_is_body_pose_times_arm_kinematics(env_id, make_env, place_vehicle):
    env = make_env(env_id)
    _, info = env.reset(seed=0)
    rng = np.random.default_rng(0)
    checked = 0
    for t in range(30):
        p, R = np.asarray(info["uav_pos"]), quat_to_matrix(info["uav_quat"])
        expected = p + R @ spec.arm_forward_kinematics(info["arm_q"])
        np.testing.assert_allclose(info["ee_pos"], expected, atol=1e-9, err_msg=f"step {t}")
        checked += 1
        action = 0.3 * rng.uniform(-1.0, 1.0, 6)
        action[0] += spec.thrust_to_action(spec.HOVER_THRUST)
        action[4:6] = rng.uniform(-1.0, 1.0, 2)  # swing the arm over its range
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    # And at a tilted pose with the arm folded.
    quat = np.array([0.9, 0.2, -0.3, 0.25])
    place_vehicle(env, (0.4, -0.3, 1.7), quat, arm_q=(1.2, -0.9))
    ee = env.unwrapped.data.site("quadrotor/ee").xpos
    expected = (0.4, -0.3, 1.7) + quat_to_matrix(quat / np.linalg.norm(quat)) @ \
        spec.arm_forward_kinematics(np.array([1.2, -0.9]))
    np.testing.assert_allclose(ee, expected, atol=1e-9)
    assert checked > 5


# --------------------------------------------------------------------------- flight stack
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_yaw_rate_command_yaws_without_rolling(env_id, make_env, place_vehicle, hover_action):
    env = make_env(env_id, **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5))
    action = hover_action.copy()
    action[3] = 0.5  # 1 rad/s
    worst = 0.0
    for _ in range(round(1.0 / env.unwrapped.control_dt)):
        _, _, terminated, _, info = env.step(action)
        assert not terminated
        roll, pitch, yaw = euler_deg(info["uav_quat"])
        worst = max(worst, abs(roll), abs(pitch))
    assert yaw > 20.0  # positive yaw rate turns counter-clockwise seen from above (FLU, z up)
    assert worst < 2.0, f"rolled/pitched {worst:.2f} deg while yawing"


@pytest.mark.parametrize("axis", [pytest.param(0, id="roll"),
                                  pytest.param(1, id="pitch"),
                                  pytest.param(2, id="yaw")])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_body_rate_step_settles_within_settling_time(env_id, axis, make_env, place_vehicle, hover_action):
    env = make_env(env_id, **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5))
    action = hover_action.copy()
    action[1 + axis] = 0.25
    setpoint = 0.25 * spec.MAX_BODY_RATES[axis]
    dofs, dt = _free_dofs(env), env.unwrapped.control_dt
    settle_steps = math.ceil(spec.RATE_SETTLING_TIME / dt - 1e-9)
    rates = []
    for _ in range(settle_steps + 10):
        env.step(action)
        rates.append(env.unwrapped.data.qvel[dofs][3 + axis])  # body-frame rate (free joint)
    error = np.abs(np.array(rates[settle_steps - 1:]) / setpoint - 1.0)
    assert error.max() < 0.05, f"rate error after {spec.RATE_SETTLING_TIME} s: {error.max():.1%}"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_arm_servos_reach_their_targets(env_id, make_env, place_vehicle, hover_action):
    env = make_env(env_id, **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5))
    action = hover_action.copy()
    targets = np.array([0.5, -0.5])
    action[4:6] = targets / spec.JOINT_RANGE[1]
    for _ in range(round(0.5 / env.unwrapped.control_dt)):
        _, _, terminated, _, info = env.step(action)
        assert not terminated
    np.testing.assert_allclose(info["arm_q"], targets, atol=0.03)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_velocity_mode_tracks_setpoint(env_id, make_env, place_vehicle):
    env = make_env(env_id, action_mode="velocity", **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.2))
    setpoint = np.array([0.5, -0.4, 0.2])  # m/s, world
    action = np.zeros(6, dtype=np.float32)
    action[0:3] = setpoint / spec.MAX_VELOCITY
    action[3] = 0.25  # 0.5 rad/s yaw rate
    dofs, dt = _free_dofs(env), env.unwrapped.control_dt
    yaws = []
    for t in range(round(2.0 / dt)):
        _, _, terminated, _, info = env.step(action)
        assert not terminated
        if t * dt >= 1.5:
            velocity = env.unwrapped.data.qvel[dofs][0:3]
            np.testing.assert_allclose(velocity, setpoint, atol=0.05, err_msg=f"t={t * dt:.2f}")
            yaws.append(euler_deg(info["uav_quat"])[2])
    yaw_rate = math.radians(yaws[-1] - yaws[0]) / ((len(yaws) - 1) * dt)
    assert yaw_rate == pytest.approx(0.5, rel=0.1)


# --------------------------------------------------------------------------- episode endings
def _face_flower_point(env, place_vehicle, point, normal) -> None:
    yaw = facing_yaw(normal)
    place_vehicle(env, standoff_uav_pos(point, yaw), yaw_quat(yaw))


@pytest.mark.parametrize("env_id", TASK_IDS)  # the mission: tests/test_mission.py
def test_end_effector_in_flower_head_is_flower_contact(env_id, make_env, place_vehicle, hover_action):
    env = make_env(env_id)
    _, info = env.reset(seed=3)
    model, data = env.unwrapped.model, env.unwrapped.data
    disc = data.site("flower0_pollination").xpos.copy()
    normal = data.xmat[model.body("flower0_head").id].reshape(3, 3)[:, 2]  # head +z faces out
    if env_id != "SkyGrip-Hover-v0":  # flower 0 carries the target
        np.testing.assert_allclose(info["target_normal"], normal, atol=1e-9)
    _face_flower_point(env, place_vehicle, disc - 0.012 * normal, normal)  # plate inside the head
    _, reward, terminated, _, info = env.step(hover_action)
    assert terminated and info["termination_reason"] == "flower_contact"
    assert info["flower_contact"] and not info["is_success"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_standoff_is_contact_free(env_id, make_env, place_vehicle, hover_action):
    env = make_env(env_id, **CALM)
    env.reset(seed=3)
    data = env.unwrapped.data
    disc = data.site("flower0_pollination").xpos.copy()
    normal = data.xmat[env.unwrapped.model.body("flower0_head").id].reshape(3, 3)[:, 2]
    _face_flower_point(env, place_vehicle, disc + 0.04 * normal, normal)
    _, _, terminated, _, info = env.step(hover_action)
    assert not terminated and not info["flower_contact"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_hitting_the_floor_is_a_crash(env_id, make_env, place_vehicle, clear_spot):
    env = make_env(env_id, action_mode="motors", **CALM)
    env.reset(seed=0)
    place_vehicle(env, (*clear_spot(env), 0.6), rotor_thrust=0.0)
    action = np.array([-1.0] * 4 + [0.0, 0.0], dtype=np.float32)
    for _ in range(50):  # dropped from 0.6 m: the arm hits the floor after about 0.2 s
        _, reward, terminated, _, info = env.step(action)
        if terminated:
            break
    assert terminated and info["termination_reason"] == "crash"
    assert not info["flower_contact"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_flipping_over_is_a_crash(env_id, make_env, place_vehicle, hover_action):
    env = make_env(env_id, **CALM)
    env.reset(seed=0)
    place_vehicle(env, (0.0, 0.0, 1.5), (0.0, 1.0, 0.0, 0.0))  # upside down
    _, _, terminated, _, info = env.step(hover_action)
    assert terminated and info["termination_reason"] == "crash"


@pytest.mark.parametrize("position", [(3.5, 0.0, 1.5), (0.0, -3.5, 1.5), (-3.4, 3.4, 1.0)])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_leaving_the_room_ends_the_episode(env_id, position, make_env, place_vehicle, hover_action):
    env = make_env(env_id, **CALM)
    env.reset(seed=0)
    place_vehicle(env, position)  # beyond the walls, touching nothing
    obs, _, terminated, _, info = env.step(hover_action)
    assert terminated and info["termination_reason"] == "out_of_room"
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_hover_start_is_not_terminal(env_id, make_env, hover_action):
    env = make_env(env_id)
    for seed in range(5):
        env.reset(seed=seed)
        _, _, terminated, _, info = env.step(hover_action)
        assert not terminated, (seed, info["termination_reason"])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observation_shows_the_action_just_applied(env_id, make_env):
    env = make_env(env_id)
    env.reset(seed=0)
    for action in (np.array([-0.2, 0.1, -0.1, 0.05, 0.3, -0.2]), np.array([-0.3, 0.0, 0.0, 0.0, 1.5, -2.0])):
        obs, *_ = env.step(action.astype(np.float32))
        np.testing.assert_allclose(obs[20:26], np.clip(action, -1.0, 1.0), atol=1e-6)


def test_wind_drag_pushes_downwind_and_gusts_have_their_std(make_env, place_vehicle, hover_action):
    """Steady wind (no gusts) blows the hovering vehicle along the wind; gusts are OU with gust_std."""
    env = make_env("SkyGrip-Hover-v0", wind_speed=2.0, gust_std=0.0)
    env.reset(seed=3)
    place_vehicle(env, (0.0, 0.0, 1.5))
    wind = env.unwrapped.ground_truth_info()["wind_velocity"]
    assert np.linalg.norm(wind[:2]) == pytest.approx(2.0) and wind[2] == 0.0
    for _ in range(25):
        _, _, _, _, info = env.step(hover_action)
    drift = info["uav_pos"][:2] - np.array([0.0, 0.0])
    assert np.dot(drift, wind[:2]) / (np.linalg.norm(drift) * 2.0) > 0.95  # moves downwind
    gusty = make_env("SkyGrip-Hover-v0", wind_speed=0.0, gust_std=0.5, gust_time_constant=0.2)
    gusty.reset(seed=4)
    samples = []
    for _ in range(3000):
        place_vehicle(gusty, (0.0, 0.0, 1.5))  # keep it flying: only the wind's samples matter
        *_, info = gusty.step(hover_action)
        samples.append(info["wind_velocity"])
    std = np.std(np.array(samples), axis=0)
    np.testing.assert_allclose(std[:2], 0.5, rtol=0.15)
    assert std[2] < 0.5 * std[0]  # vertical gusts are weaker
