"""Behavioural tests of the MPPI planner on its internal model (fast, seeded)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skygrip_agents.control import HOVER_ACTION, MPPI, MPPIConfigError, MPPICost, MPPISettings, QuadModel, model_params
from skygrip_agents.control import mppi_kernels as kern

GOAL = np.array([0.0, 0.0, 1.0])


def _fly(mppi: MPPI, x: np.ndarray, goal: np.ndarray, steps: int, yaw: float = 0.0):
    plant = QuadModel(mppi.settings.timestep)
    errors = []
    for _ in range(steps):
        u = mppi.command(x[:13], goal, yaw)
        x = plant.step(x, u)
        errors.append(np.linalg.norm(x[:3] - goal))
    return x, np.array(errors)


def _random_state(rng: np.random.Generator) -> np.ndarray:
    x = QuadModel.hover_state((0.1, -0.2, 0.9), yaw=0.4)
    x[3:6] = rng.normal(scale=0.5, size=3)
    tilt = rng.normal(scale=0.2, size=4)
    tilt[0] = 1.0
    x[6:10] = _quat_mul(x[6:10], tilt / np.linalg.norm(tilt))
    x[10:13] = rng.normal(scale=0.5, size=3)
    x[13] = 11.0
    return x


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, av, bw, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)])


def test_holds_hover() -> None:
    mppi = MPPI()
    x, errors = _fly(mppi, QuadModel.hover_state(GOAL), GOAL, steps=100)
    assert errors.max() < 0.03
    assert np.linalg.norm(x[3:6]) < 0.1


def test_reaches_setpoint_one_metre_away() -> None:
    goal = GOAL + np.array([1.0, 0.0, 0.0])
    x, errors = _fly(MPPI(), QuadModel.hover_state(GOAL), goal, steps=150, yaw=0.5)
    assert errors[100:].max() < 0.05  # within 2 s, and it stays there
    yaw = math.atan2(2 * (x[6] * x[9] + x[7] * x[8]), 1 - 2 * (x[8] ** 2 + x[9] ** 2))
    assert abs(yaw - 0.5) < 0.05


def test_same_seed_same_controls_and_limits_respected() -> None:
    settings = MPPISettings(num_samples=256, control_high=(0.2, 0.3, 0.3, 0.3))
    x = QuadModel.hover_state(GOAL)
    far = GOAL + np.array([3.0, -3.0, 1.0])  # pushes every control to its limit
    a, b = MPPI(settings), MPPI(settings)
    ua, ub = a.command(x, far), b.command(x, far)
    np.testing.assert_array_equal(ua, ub)
    for mppi in (a,):
        for _ in range(5):
            u = mppi.command(x, far)
            assert np.all(u >= -1.0) and np.all(u <= np.array(settings.control_high))
            controls = mppi.sampled_controls
            assert controls.min() >= -1.0 and controls.max() <= 0.3


def test_warm_start_shifts_the_plan() -> None:
    mppi = MPPI(MPPISettings(num_samples=128, horizon=10, noise_std=(0.0, 0.0, 0.0, 0.0)))
    np.testing.assert_allclose(mppi.plan, np.tile([HOVER_ACTION, 0, 0, 0], (10, 1)))
    ramp = np.linspace(-0.5, 0.5, 40).reshape(10, 4)
    mppi.plan = ramp  # with zero noise the solve returns its nominal
    x = QuadModel.hover_state(GOAL)
    mppi.command(x, GOAL)
    first = mppi.plan
    mppi.command(x, GOAL)
    np.testing.assert_allclose(mppi.plan[:-1], first[1:])
    np.testing.assert_allclose(mppi.plan[-1], first[-1])
    mppi.reset()
    np.testing.assert_allclose(mppi.plan[0], [HOVER_ACTION, 0, 0, 0])
    assert mppi.feedback_gain is None


def test_step_adjoint_matches_finite_differences() -> None:
    rng = np.random.default_rng(3)
    x = _random_state(rng)
    u = rng.uniform(-0.8, 0.8, 4)
    prm = model_params(0.02, wind=np.array([0.5, -0.2, 0.1]), external_force=np.ones(3))
    jac = np.empty((14, 14))
    step = np.empty(14)
    for i in range(14):
        e = np.zeros(14)
        e[i] = 1e-6
        plus, minus = np.empty(14), np.empty(14)
        kern.step_array(x + e, u, prm, plus)
        kern.step_array(x - e, u, prm, minus)
        jac[:, i] = (plus - minus) / 2e-6
    adj = rng.normal(size=14)
    kern.step_vjp(x, u, prm, adj, step)
    np.testing.assert_allclose(step, jac.T @ adj, atol=1e-7)


def _solve(settings: MPPISettings, x: np.ndarray, goal: np.ndarray) -> np.ndarray:
    mppi = MPPI(settings)  # fresh planner, same seed -> the same sampled noise
    return mppi.command(x, goal, 0.3)


@pytest.mark.parametrize("seed", [0, 1])
def test_feedback_gain_matches_finite_differences(seed: int) -> None:
    settings = MPPISettings(
        num_samples=24, horizon=8, temperature=2.0, seed=seed, feedback=True,
        feedback_weight_fraction=1.0, feedback_max_samples=24,
    )  # fmt: skip
    x0 = _random_state(np.random.default_rng(seed))
    goal = np.array([0.3, 0.1, 1.2])
    mppi = MPPI(settings)
    mppi.command(x0, goal, 0.3)
    gain = mppi.feedback_gain
    assert gain.shape == (4, 13)
    eps = 1e-5
    numeric = np.empty((4, 13))
    for i in range(13):
        xs = []
        for sign in (1.0, -1.0):
            x = x0.copy()
            if 6 <= i < 9:  # rotation vector in the body frame
                dq = np.zeros(4)
                dq[0], dq[1 + i - 6] = 1.0, 0.5 * sign * eps
                x[6:10] = _quat_mul(x0[6:10], dq / np.linalg.norm(dq))
            else:
                x[i + 1 if i >= 9 else i] += sign * eps
            xs.append(_solve(settings, x, goal))
        numeric[:, i] = (xs[0] - xs[1]) / (2 * eps)
    scale = np.abs(numeric).max()
    assert scale > 1e-3  # the test exercises a non-trivial gain
    np.testing.assert_allclose(gain, numeric, atol=1e-4 * scale + 1e-6)


def test_feedback_command_corrects_toward_the_plan() -> None:
    mppi = MPPI(MPPISettings(num_samples=256, feedback=True))
    x = QuadModel.hover_state(GOAL)
    u0 = mppi.command(x, GOAL)
    low = x.copy()
    low[2] -= 0.2  # below the plan: more thrust
    u_low = mppi.feedback_command(low)
    mppi.command(x, GOAL)
    u_nominal = mppi.feedback_command(x)
    assert u_low[0] > u_nominal[0] > -1.0
    assert np.all(np.abs(u_low) <= 1.0) and u0.shape == (4,)


def test_feedback_command_needs_a_plan() -> None:
    with pytest.raises(RuntimeError, match="command"):
        MPPI(MPPISettings(num_samples=16, horizon=4)).feedback_command(np.zeros(13))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"horizon": 0}, "horizon"),
        ({"num_samples": 1}, "num_samples"),
        ({"timestep": -0.01}, "timestep"),
        ({"temperature": 0.0}, "temperature"),
        ({"noise_correlation": 1.0}, "noise_correlation"),
        ({"noise_std": (0.1, -0.1, 0.1, 0.1)}, "noise_std[1]"),
        ({"noise_std": (0.1, 0.1)}, "noise_std"),
        ({"control_low": (-1.0, 0.5, -1.0, -1.0), "control_high": (1.0, 0.2, 1.0, 1.0)},
         "control_high[1]"),
        ({"control_high": (1.5, 1.0, 1.0, 1.0)}, "control_high[0]"),
        ({"feedback_weight_fraction": 1.5}, "feedback_weight_fraction"),
        ({"horizon": 3.5}, "horizon"),
    ],
)  # fmt: skip
def test_settings_validation_names_the_parameter(kwargs: dict, name: str) -> None:
    with pytest.raises(MPPIConfigError, match=name.replace("[", r"\[").replace("]", r"\]")):
        MPPISettings(**kwargs)


def test_cost_validation_names_the_weight() -> None:
    with pytest.raises(MPPIConfigError, match="MPPICost.tilt"):
        MPPICost(tilt=-1.0)
    with pytest.raises(ValueError):  # MPPIConfigError is a ValueError
        MPPICost(position=float("nan"))


def test_plan_setter_checks_the_shape_and_clips() -> None:
    mppi = MPPI(MPPISettings(num_samples=16, horizon=4, control_high=(0.5, 1.0, 1.0, 1.0)))
    mppi.plan = np.full((4, 4), 0.8)
    np.testing.assert_allclose(mppi.plan[:, 0], 0.5)
    with pytest.raises(ValueError, match="plan"):
        mppi.plan = np.zeros((3, 4))
    with pytest.raises(RuntimeError, match="command"):  # a given plan is no solve
        mppi.feedback_command(np.zeros(13))


def test_state_shape_is_checked() -> None:
    mppi = MPPI(MPPISettings(num_samples=16, horizon=4))
    with pytest.raises(ValueError, match="shape"):
        mppi.command(np.zeros(12), GOAL)


def test_plate_clearance_along_a_trajectory_is_the_nearest_corners_least_distance() -> None:
    """Each row: n . (p + R r) less the plate's half sides projected on n, with R from the
    row's quaternion; the result is the smallest over the rows."""
    from skygrip_agents.control import plate_clearance_along
    from skygrip_env import quat_to_mat

    rng = np.random.default_rng(3)
    normal, point = np.array([-0.6, 0.8, 0.0]), np.array([0.2, 1.0, 1.2])
    offset, axes = np.array([0.16, 0.01, -0.29]), (np.array([0.0, 0.025, 0.0]), np.array([0.0, 0.0, 0.025]))
    traj = np.stack([_random_state(rng) for _ in range(6)])
    expected = []
    for x in traj:
        rot = quat_to_mat(x[6:10])
        corner = normal @ rot @ offset - abs(normal @ rot @ axes[0]) - abs(normal @ rot @ axes[1])
        expected.append(normal @ x[0:3] - normal @ point + corner)
    assert plate_clearance_along(traj, 5.0 * normal, point, offset, axes) == pytest.approx(min(expected))
    assert plate_clearance_along(traj[2:3], normal, point, offset, axes) == pytest.approx(expected[2])


def test_plan_clearance_is_where_the_plan_takes_the_plate() -> None:
    """inf before a plan; a plan holding still expects the plate where it is, a plan toward
    the plane expects it nearer, the more so the further along the plan it looks."""
    from skygrip_agents.control import plate_clearance_along

    normal, start = np.array([1.0, 0.0, 0.0]), QuadModel.hover_state(GOAL)
    point = GOAL + np.array([0.5, 0.0, 0.0])  # the plane 0.5 m ahead of the vehicle, facing it
    offset = np.array([0.16, 0.0, -0.29])
    axes = np.array([[0.0, 0.025, 0.0], [0.0, 0.0, 0.025]])
    mppi = MPPI(MPPISettings(num_samples=128))
    mppi.set_end_effector(offset, axes)
    assert mppi.plan_clearance(-normal, point) == math.inf
    now = plate_clearance_along(start[None], -normal, point, offset, axes)
    assert now == pytest.approx(0.5 - 0.16)
    mppi.command(start[:13], GOAL)
    assert now - 0.01 < mppi.plan_clearance(-normal, point) <= now + 1e-9
    mppi.reset(0)
    mppi.set_end_effector(offset, axes)
    mppi.command(start[:13], GOAL + np.array([0.4, 0.0, 0.0]))
    whole = mppi.plan_clearance(-normal, point)
    assert whole < now - 0.05
    # Looking ahead 0 s is the state it solved from; 0.5 s sees less of the way in than the
    # 0.6 s horizon (the first 0.3 s the vehicle pitches toward the plane, which swings the
    # arm's tip back, and gathers speed).
    assert mppi.plan_clearance(-normal, point, 0.0) == pytest.approx(now)
    assert whole < mppi.plan_clearance(-normal, point, 0.5) < now - 0.02
    with pytest.raises(ValueError, match="ahead"):
        mppi.plan_clearance(-normal, point, -0.1)
