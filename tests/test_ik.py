"""Arm IK and UAV / arm target split (pure maths, no env needed)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from skygrip_agents.control import ik
from skygrip_env import quat_to_mat, robot_spec

Q_LO, Q_HI = robot_spec.JOINT_RANGE
EE_X = robot_spec.ARM_BASE[0] + robot_spec.EE_OFFSET[0]


def _grid_q(n: int = 21) -> list[np.ndarray]:
    g = np.linspace(Q_LO, Q_HI, n)
    return [np.array([a, b]) for a in g for b in g]


def _random_q(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(Q_LO, Q_HI, size=(n, 2))


def _random_quat(rng: np.random.Generator, max_tilt: float) -> np.ndarray:
    """Attitude with random yaw and a tilt up to ``max_tilt`` rad, (w, x, y, z)."""
    yaw = rng.uniform(-math.pi, math.pi)
    axis = np.array([*rng.normal(size=2), 0.0])
    axis /= np.linalg.norm(axis)
    tilt = rng.uniform(0.0, max_tilt)
    q_tilt = np.array([math.cos(tilt / 2), *(math.sin(tilt / 2) * axis)])
    q_yaw = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    w1, x1, y1, z1 = q_yaw
    w2, x2, y2, z2 = q_tilt
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


# Brute-force y-z workspace of the joint box, for nearest-point checks.
_G = np.linspace(Q_LO, Q_HI, 481)
_Q1, _Q2 = (a.ravel() for a in np.meshgrid(_G, _G, indexing="ij"))
_L1, _L2 = robot_spec.LINK1_LENGTH, robot_spec.LINK2_LENGTH
_WORKSPACE = np.column_stack(  # EE_OFFSET is along the tip's x, so it drops out of y-z
    [
        robot_spec.ARM_BASE[1] + _L1 * np.sin(_Q1) + _L2 * np.sin(_Q1 + _Q2),
        robot_spec.ARM_BASE[2] - _L1 * np.cos(_Q1) - _L2 * np.cos(_Q1 + _Q2),
    ]
)
_GRID_STEP_M = (_L1 + _L2) * (_G[1] - _G[0])


def _grid_distance(p: np.ndarray) -> float:
    """Brute-force y-z distance from ``p`` (3,) to the box's workspace, m."""
    return float(np.min(np.hypot(_WORKSPACE[:, 0] - p[1], _WORKSPACE[:, 1] - p[2])))


def test_brute_force_workspace_matches_robot_spec():
    for k in np.random.default_rng(0).integers(0, len(_Q1), 50):
        np.testing.assert_allclose(
            robot_spec.arm_forward_kinematics((_Q1[k], _Q2[k]))[1:],
            _WORKSPACE[k],
            atol=1e-15,
        )


@pytest.mark.parametrize("q", [*_grid_q(9), *_random_q(20, seed=3)])
def test_forward_kinematics_matches_robot_spec(q):
    np.testing.assert_allclose(ik.forward_kinematics(q), robot_spec.arm_forward_kinematics(q), atol=1e-15)


def test_ee_x_is_constant():
    xs = [ik.forward_kinematics(q)[0] for q in _random_q(50)]
    np.testing.assert_allclose(xs, EE_X, atol=1e-15)


def test_round_trip_over_the_joint_box():
    for q in [*_grid_q(41), *_random_q(2000, seed=1)]:
        p = ik.forward_kinematics(q)
        result = ik.solve_ik(p, q_ref=q)
        assert result.reachable
        assert Q_LO <= result.q[0] <= Q_HI and Q_LO <= result.q[1] <= Q_HI
        assert np.linalg.norm(ik.forward_kinematics(result.q) - p) < 1e-9
        np.testing.assert_allclose(result.residual, p - ik.forward_kinematics(result.q))
        # With q as the reference the solver gives q back (same branch).
        np.testing.assert_allclose(result.q, q, atol=1e-6)


def test_elbow_choice_follows_q_ref():
    q_up = np.array([0.3, 0.9])
    p = ik.forward_kinematics(q_up)
    # The mirror elbow: q2 -> -q2 and q1 -> q1 + 2 atan2(L2 sin q2, L1 + L2 cos q2).
    L1, L2 = robot_spec.LINK1_LENGTH, robot_spec.LINK2_LENGTH
    beta = math.atan2(L2 * math.sin(q_up[1]), L1 + L2 * math.cos(q_up[1]))
    q_down = np.array([q_up[0] + 2 * beta, -q_up[1]])
    assert np.all(np.abs(q_down) <= Q_HI)
    np.testing.assert_allclose(ik.forward_kinematics(q_down), p, atol=1e-12)
    np.testing.assert_allclose(ik.solve_ik(p, q_ref=q_up).q, q_up, atol=1e-9)
    np.testing.assert_allclose(ik.solve_ik(p, q_ref=q_down).q, q_down, atol=1e-9)
    np.testing.assert_allclose(ik.solve_ik(p, q_ref=[-1.0, -1.5]).q, q_down, atol=1e-9)


def test_elbow_outside_limits_is_never_chosen():
    # The mirror elbow of (1.5, 1.0) is (2.46, -1.0), beyond the q1 limit, so
    # the reference next to it is ignored.
    q = np.array([1.5, 1.0])
    p = ik.forward_kinematics(q)
    result = ik.solve_ik(p, q_ref=[1.6, -1.0])
    assert result.reachable
    np.testing.assert_allclose(result.q, q, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_unreachable_returns_nearest_point_in_the_box(seed):
    rng = np.random.default_rng(seed)
    targets = np.column_stack(
        [
            rng.uniform(-0.3, 0.5, 200),
            rng.uniform(-0.5, 0.5, 200),
            rng.uniform(-0.6, 0.3, 200),
        ]
    )
    n_unreachable = 0
    for p in targets:
        result = ik.solve_ik(p)
        d = np.hypot(*result.residual[1:])
        d_grid = _grid_distance(p)
        assert np.all(np.abs(result.q) <= Q_HI)
        assert d <= d_grid + 1e-12  # never worse than brute force
        assert d >= d_grid - _GRID_STEP_M  # and the grid is fine enough to tell
        assert result.residual[0] == pytest.approx(p[0] - EE_X)
        if d > 1e-9:
            assert not result.reachable
            n_unreachable += 1
    assert n_unreachable > 25  # the sample does exercise the unreachable branch


@pytest.mark.parametrize(
    "target_yz",
    [
        (0.0, 0.2),  # straight above joint 1
        (0.0, -0.3),  # beyond the stretched arm, straight down
        (0.5, -0.04),  # far to the left, past the q1 limit
        (-0.1, -0.12),  # inside the q2 limit's dead zone near joint 1
        (0.0, -0.04),  # at joint 1 itself
    ],
)
def test_special_unreachable_targets(target_yz):
    p = np.array([EE_X, *target_yz])
    result = ik.solve_ik(p)
    d = np.hypot(*result.residual[1:])
    d_grid = _grid_distance(p)
    assert not result.reachable
    assert d_grid - _GRID_STEP_M <= d <= d_grid + 1e-12


def test_stretched_arm_points_at_far_target():
    p = np.array([EE_X, 0.3, -0.04 - 0.3])  # 45 deg to the left, out of reach
    result = ik.solve_ik(p)
    assert not result.reachable
    np.testing.assert_allclose(result.q, [math.pi / 4, 0.0], atol=1e-12)


def test_solve_ik_is_fast():
    p_in, p_out = ik.forward_kinematics([0.4, -0.7]), np.array([0.2, 0.4, 0.1])
    for p in (p_in, p_out):
        n = 2000
        start = time.perf_counter()
        for _ in range(n):
            ik.solve_ik(p)
        per_call = (time.perf_counter() - start) / n
        assert per_call < 200e-6  # ~10-25 us on a laptop core; loose for CI


@pytest.mark.parametrize("yaw", np.linspace(-math.pi, math.pi, 13))
@pytest.mark.parametrize("q_nominal", [(0.0, 0.0), (0.4, -0.8), (-1.6, 1.6)])
def test_split_target_puts_ee_on_target_for_level_uav(yaw, q_nominal):
    target = np.array([1.2, -0.7, 1.4])
    uav_pos, q_des = ik.split_target(target, yaw, q_nominal=q_nominal)
    np.testing.assert_array_equal(q_des, q_nominal)
    R_wb = quat_to_mat([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    np.testing.assert_allclose(uav_pos + R_wb @ ik.forward_kinematics(q_des), target, atol=1e-12)
    # The level UAV at that pose needs no arm correction.
    q_corr = ik.arm_correction(target, uav_pos, [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)], q_des)
    np.testing.assert_allclose(q_corr, q_des, atol=1e-9)


def test_split_target_standoff_backs_off_along_heading():
    target, yaw = np.array([0.5, 0.5, 1.0]), 0.7
    uav0, _ = ik.split_target(target, yaw)
    uav1, _ = ik.split_target(target, yaw, standoff=0.2)
    np.testing.assert_allclose(uav1 - uav0, -0.2 * np.array([math.cos(yaw), math.sin(yaw), 0.0]))


@pytest.mark.parametrize("seed", range(5))
def test_arm_correction_with_tilted_uav_reaches_target(seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        quat = _random_quat(rng, max_tilt=0.3)
        uav_pos = rng.uniform(-2.0, 2.0, 3)
        q_true = rng.uniform(Q_LO, Q_HI, 2)
        R_wb = quat_to_mat(quat)
        target = uav_pos + R_wb @ ik.forward_kinematics(q_true)
        q = ik.arm_correction(target, uav_pos, quat, q_ref=q_true)
        assert np.all(np.abs(q) <= Q_HI)
        np.testing.assert_allclose(uav_pos + R_wb @ ik.forward_kinematics(q), target, atol=1e-9)


def test_attitude_matrix_is_orthonormal_and_normalizes():
    """The IK's body -> world rotation (skygrip_env.quat_to_mat) in its frame convention."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        quat = _random_quat(rng, max_tilt=1.0)
        R = quat_to_mat(3.0 * quat)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
    # 90 deg about z maps body x to world y.
    R = quat_to_mat([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: ik.solve_ik([0.1, 0.2]), "target_body"),
        (lambda: ik.solve_ik([0.1, np.nan, 0.0]), "target_body"),
        (lambda: ik.solve_ik([0.1, 0.0, 0.0], q_ref=[0.0]), "q_ref"),
        (lambda: ik.split_target([0, 0, 1], 0.0, q_nominal=(2.0, 0.0)), "q_nominal"),
        (lambda: ik.split_target([0, 0, 1], 0.0, standoff=-0.1), "standoff"),
        (lambda: ik.split_target([0, 0, 1], math.inf), "uav_yaw"),
        (lambda: ik.arm_correction([0, 0, 1], [0, 0, 0], [0, 0, 0, 0]), "quat"),
    ],
)
def test_invalid_input_raises_named_error(call, match):
    with pytest.raises(ik.IKError, match=match):
        call()
    assert issubclass(ik.IKError, ValueError)
