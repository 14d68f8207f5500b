"""The expert's flower safety: MPPI's clearance barriers, RECOVER's climb, the wind level, and the
expert in strong gusts with and without them."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from skygrip_agents import ExpertAgent
from skygrip_agents.control import MPPI, MPPICost, MPPISettings, QuadModel
from skygrip_agents.expert import (
    WEIGHT,
    ExpertSettings,
    FSMConfig,
    Guidance,
    Mode,
    RecoverReflex,
    Target,
    settings_for_env,
)
from skygrip_env import ConfigError, quat_to_mat, yaw_of_quat
from skygrip_env import robot_spec as spec

EE = spec.arm_forward_kinematics(np.zeros(2))  # body frame, arm straight
PLATE = np.array([[0.0, spec.PLATE_HALF_SIZE[1], 0.0], [0.0, 0.0, spec.PLATE_HALF_SIZE[2]]])
FACE_X = 1.0  # a flower face at x = 1 m facing -x; the vehicle looks along +x


def _fly_at_flower(cost: MPPICost, steps: int = 100, barrier: bool = True, scale: float = 1.0):
    """Closed loop on MPPI's own model, goal 10 cm past the standoff: the EE would end inside the flower.

    Returns the smallest plate clearance (m) to the face over the run.
    """
    mppi = MPPI(MPPISettings(num_samples=256, horizon=25, cost=cost, seed=3))
    model = QuadModel(0.02)
    x = model.hover_state((FACE_X - 0.30 - EE[0], 0.0, 1.5))
    standoff_x = FACE_X - 0.04 - EE[0]  # body x that puts the EE 4 cm off the face
    goal = np.array([standoff_x + 0.10, 0.0, 1.5])
    mppi.set_end_effector(EE, PLATE)
    if barrier:
        mppi.set_barrier(np.array([-1.0, 0.0, 0.0]), np.array([FACE_X, 0.0, 1.5]), scale)
    closest = np.inf
    for _ in range(steps):
        u = mppi.command(x, goal, 0.0)
        x = model.step(x, u)
        ee_x = (x[:3] + quat_to_mat(x[6:10]) @ EE)[0]
        closest = min(closest, FACE_X - ee_x)
    return closest


def test_ee_barrier_keeps_the_plate_off_the_flower_that_the_goal_is_behind():
    on = _fly_at_flower(MPPICost())
    off = _fly_at_flower(MPPICost(), barrier=False)
    assert off < 0.0  # without the barrier MPPI flies the plate through the face
    assert on > 0.01  # with it the plate stays more than 1 cm off
    # Scale 0 is no barrier at all.
    assert _fly_at_flower(MPPICost(), barrier=True, scale=0.0) == pytest.approx(off)


def test_barrier_inputs_are_checked():
    mppi = MPPI(MPPISettings(num_samples=16, horizon=4))
    with pytest.raises(ValueError, match="normal"):
        mppi.set_barrier(np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="scale"):
        mppi.set_barrier(np.array([1.0, 0.0, 0.0]), np.zeros(3), scale=-1.0)
    with pytest.raises(ValueError, match="offset"):
        mppi.set_end_effector(np.array([0.1, np.nan, 0.0]))
    with pytest.raises(ValueError, match="MPPICost.approach_barrier"):
        MPPICost(approach_barrier=-1.0)


def test_recover_climbs_before_it_backs_off():
    s = ExpertSettings(recover_climb=0.25)
    g = Guidance(s, 0.02)
    target = Target(np.array([1.0, 0.0, 1.2]), np.array([-1.0, 0.0, 0.0]))
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    standoff = np.array(1.0 - EE[0], dtype=float)
    low = np.array([standoff, 0.0, 1.2 - EE[2]])  # at the standoff, EE level with the target
    goal, _ = g.goal(Mode.RECOVER, target, low, quat)
    np.testing.assert_allclose(goal[:2], [standoff, 0.0], atol=1e-9)  # straight up, not out yet
    assert goal[2] == pytest.approx(low[2] + 0.25)
    high = low + np.array([0.0, 0.0, 0.2])  # the EE now 20 cm above the target
    goal, _ = g.goal(Mode.RECOVER, target, high, quat)
    assert goal[0] == pytest.approx(standoff - s.recover_backoff)  # out along the normal, and up
    assert goal[2] == pytest.approx(low[2] + 0.25)


def test_approach_walks_its_last_leg_slowly_until_facing_the_flower():
    # A vehicle at the pre-standoff point that does not yet face the flower (the FSM waits for
    # that to start ALIGN) must not fly the last 30 cm at approach_speed: development seed 3008
    # (camera mount error) flew in at 0.5 m/s while turning and touched the flower.
    s = settings_for_env("SkyGrip-Approach-v0")
    target = Target(np.array([1.0, 0.0, 1.2]), np.array([-1.0, 0.0, 0.0]))  # facing yaw 0
    p_des = np.array([1.0 - EE[0], 0.0, 1.2 - EE[2]])
    near = p_des + np.array([-0.2, 0.0, 0.0])  # 20 cm out in front of the standoff
    half = (s.fsm.align_heading_tol + 0.05) / 2.0
    for quat, speed in ((np.array([1.0, 0.0, 0.0, 0.0]), s.approach_speed),  # facing
                        (np.array([np.cos(half), 0.0, 0.0, np.sin(half)]), s.align_speed)):  # past the gate
        g = Guidance(s, 0.02)
        goal, _ = g.goal(Mode.APPROACH, target, near, quat)
        np.testing.assert_allclose(goal, p_des, atol=1e-9)  # the standoff either way
        ref, vel = g.reference(Mode.APPROACH, near, goal)
        assert np.linalg.norm(ref - near) == pytest.approx(speed * 0.02)
        assert np.linalg.norm(vel) == pytest.approx(speed)
    far = p_des + np.array([-1.0, 0.0, 0.0])  # far out, still turned: the pre-standoff point, full speed
    goal, _ = g.goal(Mode.APPROACH, target, far, quat)
    np.testing.assert_allclose(goal, p_des - s.approach_offset * np.array([1.0, 0.0, 0.0]), atol=1e-9)
    g.restart_reference()
    ref, _ = g.reference(Mode.APPROACH, far, goal)
    assert np.linalg.norm(ref - far) == pytest.approx(s.approach_speed * 0.02)


def test_wind_level_rises_fast_and_decays_slowly():
    g = Guidance(ExpertSettings(wind_prior=0.0), 0.02)
    for _ in range(10):
        g.observe_disturbance(np.array([1.0, 0.0, 0.0]))
    assert g.wind_level > 0.95  # 10 steps (0.2 s) of a 1 N push
    for _ in range(10):
        g.observe_disturbance(np.zeros(3))
    assert g.wind_level > 0.85  # 0.2 s of calm barely lowers it
    g.reset()
    assert g.wind_level == 0.0


def test_an_episode_starts_with_the_barriers_on_until_the_observer_has_seen_the_air():
    """The wind prior: before the disturbance observer has had time to see the air, the barriers'
    fade assumes ``wind_prior`` (full weight), decaying with ``wind_prior_time``; the wind level
    itself stays what the observer saw."""
    settings = ExpertSettings()
    assert settings.wind_prior > settings.barrier_wind[1] and settings.wind_prior_time == 0.3
    g = Guidance(settings, 0.02)
    assert g.wind_fade == 1.0 and g.wind_level == 0.0

    def observe(force: float, seconds: float) -> None:
        for _ in range(round(seconds / 0.02)):
            g.observe_disturbance(np.array([force, 0.0, 0.0]))

    observe(0.0, 0.1)  # prior 1 N * exp(-0.1 / 0.3) = 0.72 N: still full
    assert g.wind_fade == 1.0 and g.wind_level == 0.0
    observe(0.0, 0.4)  # 0.5 s of calm: the prior is below the calm level
    assert g.wind_fade == 0.0
    g.reset()  # every episode starts so; wind the observer sees keeps the barriers on
    observe(1.0, 1.0)
    assert g.wind_fade == 1.0
    assert Guidance(ExpertSettings(wind_prior=0.0), 0.02).wind_fade == 0.0
    with pytest.raises(ConfigError, match="wind_prior"):
        ExpertSettings(wind_prior=-1.0)


def test_the_wind_prior_saves_the_start_in_a_gust_before_the_observer_has_seen_it():
    """Development seed 4131, wind 2 m/s + gusts 1.5 m/s: the plate starts 5.6 cm from the
    flower; without the prior the barriers were still off at 0.42 s (the estimate 0.35 N, the
    air 1.5-2.8 m/s toward the flower), the plate closed to 1.5 cm by 0.52 s and touched at 0.58 s."""
    before = settings_for_env("SkyGrip-Align-v0", wind_prior=0.0, **_LATER_LAYERS_OFF)
    assert _contacts(before, [4131]) == 1
    assert _contacts(settings_for_env("SkyGrip-Align-v0"), [4131]) == 0


def _planning_fsm(min_planned: float) -> FSMConfig:
    return dataclasses.replace(ExpertSettings().fsm, min_planned_ee_clearance=min_planned)


# The safety layers added after the wind prior and the heading weight, off: the tests of those
# compare against the expert they were measured on.
_LATER_LAYERS_OFF = {"fsm": _planning_fsm(0.0), "escape_swing": 0.0}


def _contacts(settings: ExpertSettings, seeds, wind: tuple[float, float] = (2.0, 1.5)) -> int:
    env = gym.make("SkyGrip-Align-v0", wind_speed=wind[0], gust_std=wind[1])
    u = env.unwrapped
    agent = ExpertAgent(settings, "state", "rates", u.control_dt)
    touched = 0
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        agent.reset(seed)
        while True:
            obs, _, term, trunc, info = env.step(agent.act(obs))
            if term or trunc:
                break
        touched += info["termination_reason"] == "flower_contact"
    env.close()
    return touched


def test_barriers_and_climb_stop_the_contacts_of_strong_gusts():
    # Development seeds (not report seeds) on which the expert without its safety touched 6 of 10.
    seeds = [3000, 3001, 3002, 3003, 3004, 3010, 3011, 3012, 3013, 3014]
    unsafe = settings_for_env(
        "SkyGrip-Align-v0", recover_climb=0.0, fsm=FSMConfig(align_recover_tol=0.6),
        mppi=MPPISettings(cost=MPPICost(ee_barrier=0.0, body_barrier=0.0, approach_barrier=0.0)))
    assert _contacts(unsafe, seeds) >= 4
    assert _contacts(settings_for_env("SkyGrip-Align-v0"), seeds) == 0


def test_barrier_holds_the_heading():
    """With a barrier on, the yaw weight gains ``barrier_yaw``: on MPPI's own model, with a goal
    behind the flower's face, the plan turns less far from the flower to find clearance."""
    def worst_yaw(barrier_yaw: float, seed: int) -> float:
        cost = MPPICost(barrier_yaw=barrier_yaw)
        mppi = MPPI(MPPISettings(num_samples=256, horizon=25, cost=cost, seed=seed))
        model = QuadModel(0.02)
        x = model.hover_state((FACE_X - 0.06 - EE[0], 0.0, 1.5))
        goal = np.array([FACE_X - 0.04 - EE[0] + 0.10, 0.0, 1.5])
        mppi.set_end_effector(EE, PLATE)
        mppi.set_barrier(np.array([-1.0, 0.0, 0.0]), np.array([FACE_X, 0.0, 1.5]), 1.0)
        worst = 0.0
        for _ in range(100):
            x = model.step(x, mppi.command(x, goal, 0.0))
            worst = max(worst, abs(yaw_of_quat(x[6:10])))
        return worst

    held = [worst_yaw(8.0, seed) for seed in (1, 2, 3)]
    loose = [worst_yaw(0.0, seed) for seed in (1, 2, 3)]
    assert np.mean(held) < 0.7 * np.mean(loose)


def test_expert_keeps_facing_the_flower_in_gusts():
    """Development seeds 3005 and 3018, wind 2 m/s + gusts 1.5 m/s: without the barrier's heading
    weight the expert turned 60-85 deg away under the barriers, and its arm, reaching in the
    body's y-z plane, then reached sideways into the flower. Compared without the wind prior
    (whose full barriers at the start change these seeds' first steps: without the weight the
    heading then stays within 38 deg) and the layers added after it (the planned clearance and
    RECOVER's arm swing: without the weight 44 deg with them), and held with the defaults too."""
    preset = settings_for_env("SkyGrip-Align-v0").mppi.cost
    cases = ((preset.barrier_yaw, None, 45.0), (preset.barrier_yaw, 0.0, 45.0), (0.0, 0.0, None))
    for barrier_yaw, wind_prior, worst_allowed in cases:
        cost = dataclasses.replace(preset, barrier_yaw=barrier_yaw)
        prior = {} if wind_prior is None else {"wind_prior": wind_prior, **_LATER_LAYERS_OFF}
        settings = settings_for_env("SkyGrip-Align-v0", mppi=MPPISettings(cost=cost), **prior)
        env = gym.make("SkyGrip-Align-v0", wind_speed=2.0, gust_std=1.5)
        agent = ExpertAgent(settings, "state", "rates", env.unwrapped.control_dt)
        worst = 0.0
        for seed in (3005, 3018):
            obs, _ = env.reset(seed=seed)
            agent.reset(seed)
            while True:
                obs, _, term, trunc, info = env.step(agent.act(obs))
                n = info["target_normal"]
                off = yaw_of_quat(info["uav_quat"]) - np.arctan2(-n[1], -n[0])
                worst = max(worst, abs(np.degrees(np.angle(np.exp(1j * off)))))
                if term or trunc:
                    break
        env.close()
        if worst_allowed is None:
            # The check can fail: without the weight the heading goes past the bound the weight
            # keeps (50 deg on seed 3005 with RECOVER's level climb; 60-85 deg before it).
            assert worst > 45.0
        else:
            assert worst < worst_allowed


def _leaning_away(degrees: float) -> np.ndarray:
    """Attitude (wxyz) facing +x, pitched nose-up by ``degrees``: body z leans toward -x, away
    from a flower at +x whose normal is -x."""
    half = np.radians(-degrees) / 2
    return np.array([np.cos(half), 0.0, np.sin(half), 0.0])


def test_lean_swing_predicts_the_arm_tip_swing_of_the_lean_a_push_will_take():
    g = Guidance(ExpertSettings(lean_lookahead=1.0), 0.02)
    normal = np.array([-1.0, 0.0, 0.0])
    level = np.array([1.0, 0.0, 0.0, 0.0])
    assert g.lean_swing(normal, level) == 0.0  # no push estimated yet
    g.observe_disturbance(np.array([2.0, 0.0, 0.0]))  # 2 N toward the flower
    weight = spec.TOTAL_MASS * spec.GRAVITY
    lean = np.arctan2(2.0, weight)
    hang = -EE[2]
    assert g.lean_swing(normal, level) == pytest.approx(hang * np.sin(lean), rel=1e-9)
    # Already leaning half of it: only the rest is still to come; leaning all of it: none.
    half = g.lean_swing(normal, _leaning_away(np.degrees(lean) / 2))
    assert 0.4 * hang * np.sin(lean) < half < 0.6 * hang * np.sin(lean)
    assert g.lean_swing(normal, _leaning_away(np.degrees(lean) + 1.0)) == 0.0
    g.observe_disturbance(np.array([-2.0, 0.0, 0.0]))  # a push away from the flower takes no lean toward it
    assert g.lean_swing(normal, level) == 0.0
    # The factor scales it; 0 is off.
    g2 = Guidance(ExpertSettings(lean_lookahead=1.5), 0.02)
    g2.observe_disturbance(np.array([2.0, 0.0, 0.0]))
    assert g2.lean_swing(normal, level) == pytest.approx(1.5 * hang * np.sin(lean))
    g0 = Guidance(ExpertSettings(lean_lookahead=0.0), 0.02)
    g0.observe_disturbance(np.array([2.0, 0.0, 0.0]))
    assert g0.lean_swing(normal, level) == 0.0


def test_the_fsm_sees_the_clearance_less_the_coming_swing():
    target = Target(np.array([1.0, 0.0, 1.2]), np.array([-1.0, 0.0, 0.0]))
    level = np.array([1.0, 0.0, 0.0, 0.0])
    ee = np.array([1.0 + 0.04 - 0.05, 0.0, 1.2])  # 5 cm in front of the flower's face (x = 1.04)
    p = ee - EE
    g = Guidance(ExpertSettings(), 0.02)
    calm = g.fsm_inputs(1.0, target, p, np.zeros(3), ee, level)
    assert calm.ee_clearance == pytest.approx(0.05)
    g.observe_disturbance(np.array([2.0, 0.0, 0.0]))
    pushed = g.fsm_inputs(1.0, target, p, np.zeros(3), ee, level)
    assert pushed.ee_clearance == pytest.approx(max(0.0, 0.05 - g.lean_swing(target.normal, level)))
    assert pushed.ee_clearance < FSMConfig().min_ee_clearance  # so the FSM goes to RECOVER


def _escape(reflex: RecoverReflex, quat, vz: float, climb: float, target: Target | None = None,
            force=(0.0, 0.0, 0.0)) -> np.ndarray:
    x = np.concatenate([[0.0, 0.0, 1.5], [0.0, 0.0, vz], quat, np.zeros(3)])
    return reflex.climb_command(x, climb, target, x[0:3] + EE, np.asarray(force))


def test_recover_climb_is_level_and_arrives_at_rest():
    agent = RecoverReflex(settings_for_env("SkyGrip-Align-v0"))
    hover = spec.thrust_to_action(spec.HOVER_THRUST)
    # From rest, far below its height: more than hover thrust, no body rates when level.
    u = _escape(agent, np.array([1.0, 0.0, 0.0, 0.0]), 0.0, 0.25)
    assert u[0] > hover + 0.1
    np.testing.assert_allclose(u[1:], 0.0, atol=1e-12)
    # Pitched nose-up (leaning away from a flower ahead): a nose-down pitch rate levels it.
    u = _escape(agent, _leaning_away(10.0), 0.0, 0.25)
    assert u[2] > 0.1 and abs(u[1]) < 1e-9 and u[3] == 0.0
    # Rising fast near its height: less than hover thrust (it brakes).
    assert _escape(agent, np.array([1.0, 0.0, 0.0, 0.0]), 1.5, 0.02)[0] < hover


def test_the_climb_leans_away_only_as_far_as_the_plates_clearance_affords():
    """Pushed toward the flower, the climb leans away against the push, but never so far that the
    arm's tip (ARM_HANG below the body) would swing within 1.5 cm of the flower's plane."""
    settings = settings_for_env("SkyGrip-Align-v0")
    reflex = RecoverReflex(settings)
    normal = np.array([-1.0, 0.0, 0.0])  # the flower faces -x: a push along +x pushes toward it
    plate = np.zeros(3)
    push = np.array([3.0, 0.0, 0.0])
    # The face stands standoff (4 cm) behind the target, along the normal.
    far = Target(np.array([0.42, 0.0, 0.0]), normal)  # the plate 46 cm in front of the face: room to lean
    near = Target(np.array([-0.03, 0.0, 0.0]), normal)  # the plate 1 cm in front of the face
    assert reflex.affordable_lean(far, plate, push) == pytest.approx(np.arctan2(3.0, WEIGHT))
    assert reflex.affordable_lean(near, plate, push) == 0.0
    assert reflex.affordable_lean(far, plate, -push) == 0.0  # a push away from it takes no lean
    level = np.array([1.0, 0.0, 0.0, 0.0])
    pitched_away = _escape(reflex, level, 0.0, 0.25, far, push)
    assert pitched_away[2] < -0.05  # a nose-up pitch rate: body z tilts away from the flower (-x)
    np.testing.assert_allclose(_escape(reflex, level, 0.0, 0.25, near, push)[1:], 0.0, atol=1e-12)


def test_level_climb_saves_the_start_in_a_gust_toward_the_flower():
    """Development seeds 4014 and 4051, wind 2 m/s + gusts 1.5 m/s: the episode starts at rest,
    the plate 5 cm from the flower, in air moving 3-5 m/s toward it. Leaning against the push
    swung the arm's tip into the flower within 0.16 s; the lean lookahead's RECOVER and its
    level climb keep it off."""
    seeds = [4014, 4051]
    old = settings_for_env("SkyGrip-Align-v0", escape_accel=0.0, lean_lookahead=0.0)
    assert _contacts(old, seeds) == 2
    assert _contacts(settings_for_env("SkyGrip-Align-v0"), seeds) == 0


def test_barrier_raises_the_position_weight_by_its_scale_and_clear_restores_it():
    from skygrip_agents.control import mppi_kernels as kern

    cost = MPPICost(position=50.0, barrier_position=100.0)
    mppi = MPPI(MPPISettings(num_samples=16, horizon=4, cost=cost))
    assert mppi._weights_cost[kern.W_POS] == 50.0
    mppi.set_barrier(np.array([-1.0, 0.0, 0.0]), np.array([FACE_X, 0.0, 1.5]), 0.5)
    assert mppi._weights_cost[kern.W_POS] == pytest.approx(100.0)
    mppi.clear_barrier()
    assert mppi._weights_cost[kern.W_POS] == 50.0


def test_a_gust_away_from_the_flower_holds_further_out_until_the_vehicle_has_leveled():
    normal = np.array([-1.0, 0.0, 0.0])  # the flower faces -x; pushes along -x push away from it
    hang, weight = -EE[2], spec.TOTAL_MASS * spec.GRAVITY
    g = Guidance(ExpertSettings(), 0.02)

    def push(force: float, steps: int) -> None:
        for _ in range(steps):
            g.observe_disturbance(np.array([-force, 0.0, 0.0]))
            g.observe_unwind(normal)

    push(1.0, 2000)  # a steady 1 N away (40 s): the slow mean has it, a steady wind does not die
    assert g.hold_offset < 1e-4
    push(3.0, 15)  # a gust to 3 N away: the lean toward the flower it takes will unwind
    excess = hang * (3.0 / np.hypot(3.0, weight) - 1.0 / np.hypot(1.0, weight))
    assert 0.8 * excess < g.hold_offset < 1.05 * excess
    held = g.hold_offset
    push(1.0, 15)  # the gust dies: the hold stays out while the vehicle levels
    assert g.hold_offset > 0.8 * held
    g.reset()
    push(3.0, 2000)
    push(1.0, 15)  # not counted: a push that falls below its slow mean (the steady wind is taken to stay)
    assert g.hold_offset < 1e-4
    g = Guidance(ExpertSettings(unwind_backoff=0.0), 0.02)  # off: the same pushes, no offset
    push(1.0, 2000)
    push(3.0, 15)
    assert g.observe_unwind(normal) > 0.8 * excess and g.hold_offset == 0.0


def test_holding_out_for_the_unwind_stops_the_contacts_of_dying_gusts():
    # Development seeds on which the expert without it touched the flower as a gust away from it died.
    seeds = [4031, 4086, 4222]
    assert _contacts(settings_for_env("SkyGrip-Align-v0", unwind_backoff=0.0), seeds) >= 2
    assert _contacts(settings_for_env("SkyGrip-Align-v0"), seeds) == 0


def test_camera_margin_takes_the_perceived_flower_nearer():
    """obs_mode="rgbd": the target the expert flies to stands ``camera_margin`` further out along
    the flower's normal than perception places it; state observations are not moved."""
    env = gym.make("SkyGrip-Align-v0", obs_mode="rgbd")
    obs, info = env.reset(seed=3)
    agents = [ExpertAgent.for_env("SkyGrip-Align-v0", obs_mode="rgbd", camera_margin=m) for m in (0.0, 0.02)]
    for agent in agents:
        agent.reset(seed=3)
    for _ in range(20):  # both see the same frames (the first one flies); perception confirms in a few
        action = agents[0].act(obs)
        agents[1].act(obs)
        if agents[0].target_estimate is not None:
            break
        obs, _, _, _, info = env.step(action)
    assert agents[0].target_estimate is not None and agents[1].target_estimate is not None
    normal = info["target_normal"]
    shift = agents[1].target_estimate - agents[0].target_estimate
    assert np.linalg.norm(shift) == pytest.approx(0.02, abs=1e-9)
    assert float(np.dot(shift, normal)) > 0.0199  # out along the (true) normal, toward the vehicle
    env.close()

    env = gym.make("SkyGrip-Align-v0")
    obs, info = env.reset(seed=3)
    agent = ExpertAgent.for_env("SkyGrip-Align-v0", camera_margin=0.02)
    agent.reset(seed=3)
    agent.act(obs)
    np.testing.assert_allclose(agent.target_estimate, info["target_pos"], atol=1e-6)
    with pytest.raises(ConfigError, match="camera_margin"):
        ExpertSettings(camera_margin=0.2)




def test_recover_starts_when_the_plan_expects_the_plate_at_the_flower():
    """Development seeds 9350 and 9482, wind 2 m/s + gusts 1.5 m/s: in HOLD a gust MPPI could not
    hold (9482: its estimate 0.7 -> 1.9 N in 0.1 s) tilted the vehicle away and swung the plate in.
    The plan expected the plate within 1.1 cm of the flower's plane at 0.70 s while it was still
    4.4 cm out; the measured clearance called RECOVER at 0.80 s, at 0.2 cm. Reading the plan, RECOVER
    starts a step or more sooner."""
    seeds = [9350, 9482]
    assert ExpertSettings().fsm.min_planned_ee_clearance == 0.015
    assert _contacts(settings_for_env("SkyGrip-Align-v0", fsm=_planning_fsm(0.0)), seeds) == 2
    assert _contacts(settings_for_env("SkyGrip-Align-v0"), seeds) == 0


def test_recover_swings_the_arm_aside_when_the_climb_would_sweep_the_plate_across_the_head():
    """Development seeds 9230 and 9525, wind 3 m/s + gusts 1 m/s: the episode starts with the plate
    2-3 cm from the flower's face, in front of the head (9525: 7.5 cm below the centre of a 13 cm
    head), and the air pushing toward it; the level climb alone swept the plate up across the face
    and touched within 0.2 s. Swinging the arm aside carries the plate off the face sideways."""
    seeds = [9230, 9525]
    assert _contacts(settings_for_env("SkyGrip-Align-v0", escape_swing=0.0), seeds, wind=(3.0, 1.0)) == 2
    assert _contacts(settings_for_env("SkyGrip-Align-v0"), seeds, wind=(3.0, 1.0)) == 0


def test_the_swing_picks_the_side_the_plate_is_on_and_only_in_front_of_the_flower():
    settings = settings_for_env("SkyGrip-Align-v0")
    reflex = RecoverReflex(settings)
    normal = np.array([1.0, 0.0, 0.0])  # the flower faces +x: a vehicle facing it looks along -x
    target = Target(np.array([0.0, 0.0, 1.2]), normal)
    facing = np.array([0.0, 0.0, 0.0, 1.0])  # yaw 180 deg: body +y is world -y
    rest = np.zeros(2)
    swing = settings.escape_swing
    assert swing == 0.5
    # The plate 3 cm in front of the flower's face, 5 cm toward world +y (body -y) and 5 cm below
    # the target: swing toward body -y.
    face_x = -settings.standoff
    ee = np.array([face_x + 0.03, 0.05, 1.15])
    np.testing.assert_allclose(reflex.swing(rest, ee, facing, target), [-swing, 0.0])
    np.testing.assert_allclose(reflex.swing(rest, ee + [0.0, -0.2, 0.0], facing, target), [-swing, 0.0])  # held
    reflex.release()
    np.testing.assert_allclose(reflex.swing(rest, ee * [1, -1, 1], facing, target), [swing, 0.0])
    reflex.release()
    for far in (ee + [0.1, 0.0, 0.0], ee + [0.0, 0.25, 0.0]):  # 8+ cm out, 20+ cm across: no swing
        np.testing.assert_allclose(reflex.swing(rest, far, facing, target), rest)
    np.testing.assert_allclose(reflex.swing(rest, ee, facing, None), rest)  # no target: nothing to swing from
    off = RecoverReflex(settings_for_env("SkyGrip-Align-v0", escape_swing=0.0))
    np.testing.assert_allclose(off.swing(rest, ee, facing, target), rest)
    with pytest.raises(ConfigError, match="escape_swing"):
        ExpertSettings(escape_swing=2.0)



def test_a_search_that_starts_at_the_flower_first_backs_off_from_it():
    """The target lost in RECOVER (the camera, on the arm, does not see the flower from above it):
    SEARCH first flies RECOVER's back-off from the flower last flown to, facing it, rather than
    sinking to its altitude in front of the head; once out (or far), it searches, and forgets."""
    settings = settings_for_env("SkyGrip-Align-v0")
    g = Guidance(settings, 0.02)
    target = Target(np.array([1.0, 0.0, 1.2]), np.array([-1.0, 0.0, 0.0]))  # facing -x
    level = np.array([1.0, 0.0, 0.0, 0.0])
    standoff, _ = g.goal(Mode.HOLD, target, np.zeros(3), level)
    backoff = standoff + np.array([-settings.recover_backoff, 0.0, settings.recover_climb])
    above = standoff + np.array([0.0, 0.0, 0.4])  # RECOVER's climb left it above the head
    goal, yaw = g.goal(Mode.SEARCH, None, above, level)
    np.testing.assert_allclose(goal, backoff)
    assert yaw == pytest.approx(0.0)  # facing the flower (+x), not scanning
    out = standoff + np.array([-settings.recover_backoff, 0.0, 0.3])
    goal, _ = g.goal(Mode.SEARCH, None, out, level)
    np.testing.assert_allclose(goal, [out[0], out[1], settings.search_altitude])  # backed off: search
    goal, _ = g.goal(Mode.SEARCH, None, above, level)
    np.testing.assert_allclose(goal, [above[0], above[1], settings.search_altitude])  # forgotten
    # A target seen only in RECOVER (the camera may be looking elsewhere) is not remembered,
    # nor one from before a restart (the next flower of a mission).
    g.reset()
    g.goal(Mode.RECOVER, target, above, level)
    np.testing.assert_allclose(g.goal(Mode.SEARCH, None, above, level)[0][2], settings.search_altitude)
    g.goal(Mode.HOLD, target, np.zeros(3), level)
    g.restart()
    np.testing.assert_allclose(g.goal(Mode.SEARCH, None, above, level)[0][2], settings.search_altitude)
