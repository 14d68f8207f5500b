"""The camera-only student: the teacher's privileged state, the image preprocessing, fitting,
the DAgger run folder and evaluate.py on plain rgbd observations."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from skygrip_env import ConfigError, privileged_state, state_layout

torch = pytest.importorskip("torch")

from skygrip_agents.learning import CNNPolicy  # noqa: E402
from skygrip_agents.learning.student import (  # noqa: E402
    IMAGE_SIZE,
    FrameBuffer,
    StudentAgent,
    aux_target,
    fit_round,
    in_view,
    preprocess,
    train_student,
)

ROOT = Path(__file__).resolve().parents[1]
QUIET = dict(wind_speed=0.0, gust_std=0.0, depth_noise_std=0.0, depth_missing_prob=0.0)


@pytest.mark.parametrize("env_id", ["SkyGrip-Align-v0", "SkyGrip-Approach-v0"])
def test_privileged_state_is_the_state_observation(env_id):
    """With no random draw that the camera and the gusts share, an rgbd and a state env fly the same
    episode, and the teacher's privileged state is the state observation, to the bit."""
    state_env = gym.make(env_id, **QUIET)
    rgbd_env = gym.make(env_id, obs_mode="rgbd", **QUIET)
    expected, _ = state_env.reset(seed=7)
    obs, info = rgbd_env.reset(seed=7)
    rng = np.random.default_rng(0)
    for _ in range(30):
        np.testing.assert_array_equal(privileged_state(obs, info), expected)
        action = rng.uniform(-0.3, 0.3, 6).astype(np.float32)
        expected, *_ = state_env.step(action)
        obs, _, _, _, info = rgbd_env.step(action)
    assert obs["state"].shape == (state_layout("rgbd").size,)  # the student's own state has no target


def test_privileged_state_inputs_are_checked():
    env = gym.make("SkyGrip-Align-v0", obs_mode="rgbd")
    obs, info = env.reset(seed=0)
    with pytest.raises(ConfigError, match="info lacks"):
        privileged_state(obs, {})
    with pytest.raises(ConfigError, match="expected 'state'"):
        privileged_state({"rgb": obs["rgb"]}, info)
    with pytest.raises(ConfigError, match="shape"):
        privileged_state(np.zeros(10), info)


def test_preprocess_averages_blocks_and_ignores_missing_depth():
    h, w = IMAGE_SIZE
    rgb = np.zeros((2 * h, 2 * w, 3), np.uint8)
    rgb[0::2, 0::2] = 200  # a quarter of each block
    depth = np.full((2 * h, 2 * w, 1), 1.0, np.float32)
    depth[0::2, :, 0] = 0.0  # half the pixels have no return
    depth[1, 1, 0] = 3.0
    state = gym.make("SkyGrip-Align-v0", obs_mode="rgbd").reset(seed=0)[0]["state"]
    small_rgb, small_depth, heading_state = preprocess({"rgb": rgb, "depth": depth, "state": state})
    assert small_rgb.shape == (3, h, w) and small_rgb.dtype == np.uint8
    assert small_depth.shape == (1, h, w) and small_depth.dtype == np.float16
    assert heading_state.shape == (state_layout("rgbd").size,)
    assert small_rgb[0, 5, 5] == 50
    assert small_depth[0, 0, 0] == pytest.approx((1.0 + 3.0) / 2 / 2.0, abs=1e-3)  # valid pixels only, /2 m
    assert small_depth[0, 5, 5] == pytest.approx(0.5, abs=1e-3)
    depth[:2, :2] = 0.0
    assert preprocess({"rgb": rgb, "depth": depth, "state": state})[1][0, 0, 0] == 0.0  # no return at all
    for k in (2, 3):  # every block's mean, rounded half to even, at any whole multiple
        noise = np.random.default_rng(k).integers(0, 256, (k * h, k * w, 3), dtype=np.uint8)
        want = np.rint(noise.reshape(h, k, w, k, 3).astype(np.float64).mean(axis=(1, 3))).astype(np.uint8)
        got = preprocess({"rgb": noise, "depth": np.ones((k * h, k * w, 1), np.float32), "state": state})[0]
        np.testing.assert_array_equal(got, want.transpose(2, 0, 1))
    with pytest.raises(ConfigError, match="whole multiple"):
        preprocess({"rgb": rgb[:100], "depth": depth[:100], "state": state})
    with pytest.raises(ConfigError, match="obs_mode='rgbd'"):
        preprocess(state)


@pytest.mark.parametrize("visibility, near_weight", [(False, 0.0), (True, 0.0), (True, 5.0)])
def test_fitting_lowers_the_loss_on_the_teachers_steps(visibility, near_weight):
    from skygrip_agents import ExpertAgent

    env = gym.make("SkyGrip-Align-v0", obs_mode="rgbd")
    teacher = ExpertAgent.for_env("SkyGrip-Align-v0")
    data = FrameBuffer()
    obs, info = env.reset(seed=3)
    for step in range(60):
        privileged = privileged_state(obs, info)
        label = teacher.act(privileged)
        data.add(obs, privileged, label, seen=step % 3 != 0)  # some frames labelled out of view
        obs, _, terminated, truncated, info = env.step(label)
        if terminated or truncated:
            break
    torch.manual_seed(0)
    policy = CNNPolicy(visibility=visibility)
    options = dict(batch_size=32, control_batch_size=64, learning_rate=1e-3, weight_decay=0.0,
                   near_weight=near_weight)
    _, first, first_aux, first_seen = fit_round(policy, data, seed=0, steps_per_round=1, control_steps_per_round=1,
                                           **options)
    _, last, last_aux, last_seen = fit_round(policy, data, seed=0, steps_per_round=150,
                                        control_steps_per_round=300, **options)
    assert last < 0.5 * first and last_aux < first_aux
    if visibility:
        assert last_seen < first_seen
    else:
        assert first_seen == last_seen == 0.0


def test_in_view_projects_the_privileged_flower_into_the_image():
    env = gym.make("SkyGrip-Align-v0", obs_mode="rgbd", **QUIET)
    obs, info = env.reset(seed=2)
    privileged = privileged_state(obs, info)
    standoff = env.unwrapped.standoff
    # Align starts facing the flower at the pre-standoff point: the flower is in the picture.
    assert in_view(obs, privileged, standoff)
    # The same flower 2 m to the side of the vehicle is not; nor one behind the camera.
    layout = state_layout("state")
    aside = privileged.copy()
    aside[layout.target_rel] += np.cross(privileged[layout.target_normal], [0.0, 0.0, 1.0]) * 2.0
    assert not in_view(obs, aside, standoff)
    behind = privileged.copy()
    behind[layout.target_rel] = -privileged[layout.target_rel]
    behind[layout.target_normal] = -privileged[layout.target_normal]
    assert not in_view(obs, behind, standoff)


def test_student_track_holds_the_world_target_while_the_flower_is_out_of_view():
    agent = StudentAgent(policy=CNNPolicy(visibility=True), settings={"track_gain": 0.2})
    assert agent.track
    layout = state_layout("rgbd")
    state = np.zeros(layout.size)
    state[layout.uav_quat] = (np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4))  # heading +y (yaw 90 deg)
    state[layout.ee_pos] = (1.0, 2.0, 1.5)
    seen = np.array([0.3, 0.0, 0.1, -1.0, 0.0, 0.0], np.float32)  # 0.3 m ahead, 0.1 m up, facing back
    first = agent._follow(seen, 3.0, state)
    np.testing.assert_allclose(first, seen, atol=1e-6)  # the first sighting is the track
    # World: the target at ee + R(90 deg) (0.3, 0, 0.1) = (1.0, 2.3, 1.6), normal (0, -1, 0).
    moved = state.copy()
    moved[layout.ee_pos] = (1.1, 2.2, 1.5)
    unseen = agent._follow(np.array([5.0, 5.0, 5.0, 0.0, 1.0, 0.0], np.float32), -3.0, moved)
    # Heading frame at yaw 90: world (dx, dy) = (-0.1, 0.1) -> heading (0.1, 0.1).
    np.testing.assert_allclose(unseen, [0.1, 0.1, 0.1, -1.0, 0.0, 0.0], atol=1e-6)
    # A second sighting moves the track halfway (running mean: gain 1/2), a third by 1/3.
    second = agent._follow(np.array([0.1, 0.3, 0.1, -1.0, 0.0, 0.0], np.float32), 3.0, moved)
    np.testing.assert_allclose(second[:3], [0.1, 0.2, 0.1], atol=1e-6)
    agent.reset()
    fresh = agent._follow(np.array([0.2, 0.0, 0.0, -1.0, 0.0, 0.0], np.float32), -1.0, moved)
    np.testing.assert_allclose(fresh[:3], [0.2, 0.0, 0.0], atol=1e-6)  # no track: the frame's own estimate


def test_student_run_folder_loads_and_evaluate_py_scores_it(tmp_path):
    run = train_student("SkyGrip-Align-v0", rounds=2, episodes_per_round=1, steps_per_round=3,
                        control_steps_per_round=3, out=tmp_path)
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["policy"] == "cnn" and config["obs_mode"] == "rgbd" and config["track"] is True
    assert [r["round"] for r in config["round_log"]] == [0, 1]
    assert config["round_log"][0]["expert_share"] == 1.0 and config["round_log"][1]["expert_share"] == 0.5
    agent = StudentAgent(run / "policy.pt")
    assert agent.track and agent.track_gain == config["track_gain"]
    obs, _ = gym.make("SkyGrip-Align-v0", obs_mode="rgbd").reset(seed=1)
    action = agent.act(obs)
    assert action.shape == (6,) and np.all(np.abs(action) <= 1.0)
    with pytest.raises(ConfigError, match="obs_mode='rgbd'"):
        agent.act(obs["state"])
    out = tmp_path / "eval.json"
    subprocess.run([sys.executable, str(ROOT / "evaluate.py"), "--env", "SkyGrip-Align-v0", "--env-kwargs",
                    "obs_mode=rgbd", "--agent", f"torch:{run / 'policy.pt'}", "--episodes", "1",
                    "--seed", "5", "--json", str(out), "--no-progress"],
                   check=True, capture_output=True, timeout=300)
    assert json.loads(out.read_text())["episodes"] == 1


def test_student_arguments_are_checked(tmp_path):
    with pytest.raises(ConfigError, match="obs_mode='rgbd'"):
        train_student("SkyGrip-Align-v0", env_kwargs={"obs_mode": "state"}, out=tmp_path)
    with pytest.raises(ConfigError, match="report seeds"):
        train_student("SkyGrip-Align-v0", seed=199_000, out=tmp_path)
    with pytest.raises(ConfigError, match="unknown StudentTraining field.*'epochs'"):
        train_student("SkyGrip-Align-v0", epochs=3, out=tmp_path)
    with pytest.raises(ConfigError, match="near_weight=-1"):
        train_student("SkyGrip-Align-v0", near_weight=-1, out=tmp_path)
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), "--algo", "student", "--env",
                           "SkyGrip-Align-v0", "--epochs", "3", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "--epochs is for bc and dagger" in proc.stderr, proc.stderr


POLICIES = ROOT / "skygrip_agents" / "learning" / "policies"


@pytest.mark.parametrize("env_id, name", [("SkyGrip-Align-v0", "dagger"), ("SkyGrip-Approach-v0", "bc")])
def test_a_state_controller_acts_as_its_policy_on_the_same_target(env_id, name):
    """control(state, target) with a state controller is the state policy's action on the state vector
    with that target (world frame in, heading frame inside; the Approach BC has the fine features)."""
    from skygrip_agents.learning import TorchPolicyAgent, load_policy

    path = POLICIES / env_id / name / "policy.pt"
    state_policy, settings = load_policy(path)
    student = CNNPolicy(visibility=True, controller=settings)
    student.state_controller.load_state_dict(state_policy.state_dict())
    reference = TorchPolicyAgent(path)
    env = gym.make(env_id, obs_mode="rgbd")
    obs, info = env.reset(seed=3)
    for _ in range(5):
        privileged = privileged_state(obs, info)
        _, _, state = preprocess(obs)
        target = torch.as_tensor(aux_target(privileged))[None]
        with torch.no_grad():
            action = student.control(torch.as_tensor(state)[None], target)[0].numpy()
        np.testing.assert_allclose(action, reference.act(privileged), atol=1e-5)
        obs, _, _, _, info = env.step(env.action_space.sample())


def test_student_with_a_controller_trains_only_perception_and_ships_the_controller(tmp_path):
    from skygrip_agents.learning import load_policy

    path = POLICIES / "SkyGrip-Align-v0" / "dagger" / "policy.pt"
    run = train_student("SkyGrip-Align-v0", rounds=2, episodes_per_round=1, steps_per_round=3,
                        controller=path, out=tmp_path)
    source, _ = load_policy(path)
    student, settings = load_policy(run / "policy.pt")
    assert settings["controller"]["algo"] == "dagger" and settings["controller"]["source"] == str(path)
    assert student.controller is None
    for key, value in source.state_dict().items():
        assert torch.equal(student.state_controller.state_dict()[key], value), key
    log = settings["round_log"]
    assert all(np.isfinite(r["action_loss"]) for r in log)  # the controller's loss on the teacher's labels
    obs, _ = gym.make("SkyGrip-Align-v0", obs_mode="rgbd").reset(seed=1)
    action = StudentAgent(run / "policy.pt").act(obs)
    assert action.shape == (6,) and np.all(np.abs(action) <= 1.0)


def test_student_controller_is_checked(tmp_path):
    hover = POLICIES / "SkyGrip-Hover-v0" / "dagger" / "policy.pt"
    with pytest.raises(ConfigError, match="trained on SkyGrip-Hover-v0"):
        train_student("SkyGrip-Align-v0", controller=hover, out=tmp_path)
    with pytest.raises(ConfigError, match="must be a state policy"):
        train_student("SkyGrip-Align-v0", controller=POLICIES / "SkyGrip-Align-v0" / "student" / "policy.pt",
                      out=tmp_path)
    with pytest.raises(ConfigError, match="no policy file"):
        train_student("SkyGrip-Align-v0", controller=tmp_path / "missing.pt", out=tmp_path)
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), "--algo", "dagger", "--env",
                           "SkyGrip-Align-v0", "--controller", "pretrained:dagger", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "--controller is for the student" in proc.stderr, proc.stderr
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), "--algo", "student", "--env",
                           "SkyGrip-Align-v0", "--controller", "pretrained:nonesuch", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "nonesuch" in proc.stderr, proc.stderr
    assert not list(tmp_path.glob("student/*"))  # nothing half-written


def test_scan_action_hovers_level_and_turns():
    from skygrip_agents.learning.student import SCAN_YAW_RATE, scan_action
    from skygrip_env import yaw_of_quat

    layout = state_layout("rgbd")
    env = gym.make("SkyGrip-Hover-v0", **QUIET)
    obs, _ = env.reset(seed=4)
    start, yaws = obs[layout.uav_pos].copy(), [yaw_of_quat(obs[layout.uav_quat])]
    for _ in range(100):  # 2 s
        obs, _, terminated, truncated, info = env.step(scan_action(obs[:layout.size]))
        assert not (terminated or truncated), info.get("termination_reason")
        yaws.append(yaw_of_quat(obs[layout.uav_quat]))
    turned = float(np.sum(np.angle(np.exp(1j * np.diff(yaws)))))
    assert 0.6 * SCAN_YAW_RATE * 2.0 < turned < 1.2 * SCAN_YAW_RATE * 2.0
    assert np.linalg.norm(obs[layout.uav_pos] - start) < 0.15  # it stays where it was
    w, x, y, z = obs[layout.uav_quat]
    assert 1 - 2 * (x * x + y * y) > np.cos(np.radians(5))  # level


def test_student_with_scan_looks_around_until_the_first_sighting():
    from skygrip_agents.learning.student import scan_action

    policy = CNNPolicy(visibility=True)
    agent = StudentAgent(policy=policy, settings={"scan": True})
    obs, _ = gym.make("SkyGrip-Align-v0", obs_mode="rgbd").reset(seed=2)
    seen = torch.tensor([5.0])
    real = policy.perceive_seen
    policy.perceive_seen = lambda *batch: (real(*batch)[0], -seen)  # not in view
    np.testing.assert_array_equal(agent.act(obs), scan_action(obs["state"]))
    policy.perceive_seen = lambda *batch: (real(*batch)[0], seen)  # in view: control from now on
    first = agent.act(obs)
    policy.perceive_seen = lambda *batch: (real(*batch)[0], -seen)
    assert not np.array_equal(first, scan_action(obs["state"]))
    assert not np.array_equal(agent.act(obs), scan_action(obs["state"]))  # the track holds it
    with pytest.raises(ConfigError, match="scan=True needs track=True"):
        train_student("SkyGrip-Align-v0", scan=True, track=False)


def test_student_hold_margin_feeds_control_its_track_moved_out_along_the_normal():
    from skygrip_agents.learning.student import aim_target_short as aim_short
    from skygrip_agents.learning.student import preprocess

    torch.manual_seed(0)
    policy = CNNPolicy(visibility=True)
    held = StudentAgent(policy=policy, settings={"hold_margin": 0.02})
    obs, _ = gym.make("SkyGrip-Align-v0", obs_mode="rgbd").reset(seed=3)
    target = np.array([0.3, 0.1, 0.0, -0.6, 0.0, 0.8], np.float32)  # a normal of length 1
    np.testing.assert_allclose(aim_short(target, 0.02), [0.3 - 0.012, 0.1, 0.016, -0.6, 0.0, 0.8], atol=1e-7)
    policy.perceive_seen = lambda *batch: (torch.as_tensor(target)[None], torch.tensor([5.0]))
    _, _, state = preprocess(obs)
    with torch.no_grad():
        want = policy.control(torch.as_tensor(state)[None], torch.as_tensor(aim_short(target, 0.02))[None])
        plain = policy.control(torch.as_tensor(state)[None], torch.as_tensor(target)[None])
    np.testing.assert_allclose(held.act(obs), want[0].numpy(), atol=1e-6)
    assert not np.allclose(want, plain)
    with pytest.raises(ConfigError, match=r"StudentSettings.hold_margin=0.1 is out of range; allowed: \[0.0, 0.05\]"):
        StudentAgent(policy=policy, settings={"hold_margin": 0.1})


def test_plate_clearance_from_depth_is_the_distance_to_the_nearest_seen_point():
    from skygrip_agents.learning.student import PLATE_DEPTH, plate_clearance

    wall = np.full((120, 160, 1), PLATE_DEPTH + 0.05, np.float32)  # a wall 5 cm ahead of the plate
    assert plate_clearance(wall) == pytest.approx(0.05, abs=1e-6)
    wall[60, 80] = PLATE_DEPTH + 0.001  # a few stray pixels do not count
    assert plate_clearance(wall) == pytest.approx(0.05, abs=1e-6)
    assert plate_clearance(np.zeros((120, 160), np.float32)) == np.inf  # no return at all
    beside = np.zeros((120, 160), np.float32)
    beside[50:70, 150:160] = PLATE_DEPTH  # at the plate's depth, off to the side of it
    assert 0.02 < plate_clearance(beside) < 0.10
    env = gym.make("SkyGrip-Align-v0", obs_mode="rgbd")  # the env's own plate-to-flower clearance
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        assert plate_clearance(obs["depth"]) == pytest.approx(info["ee_clearance"], abs=0.01), seed


def test_escape_action_climbs_level():
    from skygrip_agents.learning.student import escape_action

    layout = state_layout("rgbd")
    env = gym.make("SkyGrip-Hover-v0", **QUIET)
    obs, _ = env.reset(seed=4)  # Hover starts perturbed: 9 deg of tilt, drifting
    start = obs[layout.uav_pos].copy()
    for step in range(25):  # 0.5 s
        obs, _, terminated, truncated, info = env.step(escape_action(obs[:layout.size]))
        assert not (terminated or truncated), info.get("termination_reason")
        w, x, y, z = obs[layout.uav_quat]
        assert 1 - 2 * (x * x + y * y) > np.cos(np.radians(10 if step < 10 else 4))  # levels at once
    rise = obs[layout.uav_pos] - start
    assert rise[2] > 0.3 and np.linalg.norm(rise[:2]) < 0.15  # ~1 m/s up within 0.2 s


def test_student_clearance_reflex_climbs_when_the_plate_nears_what_it_sees():
    from skygrip_agents.learning.student import PLATE_DEPTH, REFLEX_STEPS, escape_action

    policy = CNNPolicy(visibility=True)
    agent = StudentAgent(policy=policy, settings={"clearance_reflex": 0.01})
    obs, _ = gym.make("SkyGrip-Align-v0", obs_mode="rgbd").reset(seed=2)
    policy.perceive_seen = lambda *batch: (torch.zeros(1, 6), torch.tensor([5.0]))

    def at(clearance: float) -> dict:
        return {**obs, "depth": np.full_like(obs["depth"], PLATE_DEPTH + clearance)}

    assert not np.array_equal(agent.act(at(0.10)), escape_action(obs["state"]))  # clear: control
    assert not np.array_equal(agent.act(at(0.10)), escape_action(obs["state"]))  # not closing
    np.testing.assert_array_equal(agent.act(at(0.005)), escape_action(obs["state"]))  # 5 mm: climb
    for _ in range(REFLEX_STEPS - 1):  # ... for the reflex's time, whatever it sees
        np.testing.assert_array_equal(agent.act(at(0.10)), escape_action(obs["state"]))
    assert not np.array_equal(agent.act(at(0.10)), escape_action(obs["state"]))
    agent.reset()
    agent.act(at(0.05))
    # 5 cm -> 4 cm in one step (0.5 m/s): the plate would be there within 0.15 s
    np.testing.assert_array_equal(agent.act(at(0.04)), escape_action(obs["state"]))
    with pytest.raises(ConfigError, match=r"StudentSettings.clearance_reflex=0.5 is out of range; "
                                          r"allowed: \[0.0, 0.1\]"):
        StudentAgent(policy=policy, settings={"clearance_reflex": 0.5})


@pytest.mark.parametrize("settings", [{}, {"clearance_reflex": 0.01}])
def test_control_reads_the_track_when_the_flower_is_out_of_view(settings):
    from skygrip_agents.learning.student import preprocess

    torch.manual_seed(1)
    policy = CNNPolicy(visibility=True)
    agent = StudentAgent(policy=policy, settings=settings)
    obs, _ = gym.make("SkyGrip-Align-v0", obs_mode="rgbd").reset(seed=3)
    seen = torch.tensor([[0.2, 0.0, 0.05, -1.0, 0.0, 0.0]])
    policy.perceive_seen = lambda *batch: (seen, torch.tensor([5.0]))
    agent.act(obs)  # the first sighting starts the track
    policy.perceive_seen = lambda *batch: (torch.full((1, 6), 3.0), torch.tensor([-5.0]))  # out of view
    _, _, state = preprocess(obs)
    with torch.no_grad():
        tracked = policy.control(torch.as_tensor(state)[None], seen)[0].numpy()
    np.testing.assert_allclose(agent.act(obs), tracked, atol=1e-6)  # the same pose: the track is `seen`


def test_brake_action_stops_level_and_holds_the_height():
    from skygrip_agents.learning.student import brake_action

    layout = state_layout("rgbd")
    env = gym.make("SkyGrip-Hover-v0", **QUIET)
    obs, _ = env.reset(seed=4)
    env.unwrapped.data.qvel[:3] = (0.8, -0.3, -0.5)  # flying at 0.85 m/s, sinking at 0.5 m/s
    start = obs[layout.uav_pos].copy()
    for step in range(50):  # 1 s
        obs, _, terminated, truncated, info = env.step(brake_action(obs[:layout.size]))
        assert not (terminated or truncated), info.get("termination_reason")
        w, x, y, z = obs[layout.uav_quat]
        assert 1 - 2 * (x * x + y * y) > np.cos(np.radians(20 if step < 10 else 18))  # a lean of <= 3 m/s^2
        if step == 15:
            assert abs(obs[layout.uav_vel][2]) < 0.1  # the sink stopped within 0.3 s
    assert np.linalg.norm(obs[layout.uav_vel]) < 0.1  # stopped
    travel = obs[layout.uav_pos] - start
    assert abs(travel[2]) < 0.1 and np.linalg.norm(travel[:2]) < 0.3  # v^2 / 2a ~ 0.12 m


def test_student_track_check_brakes_when_depth_contradicts_the_track():
    from skygrip_agents.learning.student import BRAKE_STEPS, PLATE_DEPTH, brake_action

    policy = CNNPolicy(visibility=True)
    agent = StudentAgent(policy=policy, settings={"track_check": True})
    plain = StudentAgent(policy=policy)
    obs, _ = gym.make("SkyGrip-Align-v0", obs_mode="rgbd", **QUIET).reset(seed=2)
    brake = brake_action(obs["state"])

    def sees(track_ahead: float, wall: float, track_left: float = 0.0) -> dict:
        """The track `track_ahead` m ahead (and `track_left` m left), a wall `wall` m out."""
        policy.perceive_seen = lambda *batch: (
            torch.tensor([[track_ahead, track_left, 0.0, -1.0, 0.0, 0.0]]), torch.tensor([5.0]))
        return {**obs, "depth": np.full_like(obs["depth"], PLATE_DEPTH + wall)}

    def acts(a: StudentAgent, track_ahead: float, wall: float, track_left: float = 0.0) -> np.ndarray:
        a.reset()
        return a.act(sees(track_ahead, wall, track_left))

    assert not np.array_equal(acts(agent, 0.10, 0.12), brake)  # depth agrees with the track: control
    assert not np.array_equal(acts(agent, 0.60, 0.50), brake)  # far from everything: control
    np.testing.assert_array_equal(acts(agent, 0.50, 0.10), brake)  # something 10 cm out, the track 50 cm
    np.testing.assert_array_equal(acts(agent, 0.10, 1.50), brake)  # the camera sees past the track
    np.testing.assert_array_equal(acts(agent, -0.15, 1.50), brake)  # the track 15 cm off, out of view
    assert not np.array_equal(acts(agent, -0.25, 1.50), brake)  # out of view but 25 cm off
    assert not np.array_equal(acts(plain, 0.50, 0.10), brake)  # off unless the policy file asks for it
    assert not np.array_equal(acts(plain, 0.10, 1.50), brake)
    acts(agent, 0.50, 0.10)
    for _ in range(BRAKE_STEPS - 1):  # once fired it brakes for its time, whatever it sees
        np.testing.assert_array_equal(agent.act(sees(0.10, 0.12)), brake)
    assert not np.array_equal(agent.act(sees(0.10, 0.12)), brake)
    with pytest.raises(ConfigError, match="StudentSettings.track_check='yes' must be True or False"):
        StudentAgent(policy=policy, settings={"track_check": "yes"})
    with pytest.raises(ConfigError, match="track_check=True needs a student that keeps a track"):
        StudentAgent(policy=CNNPolicy(visibility=False), settings={"track_check": True})
