"""Inverse kinematics of the 2R arm and the UAV / arm split of an end-effector target.

Frames (mink style): ``w`` world (z up), ``b`` UAV body (FLU). ``p_wb`` is the
UAV position in the world, ``R_wb`` its attitude (body -> world), so a point
``p_b`` on the robot sits at ``p_w = p_wb + R_wb @ p_b``. SI units: m, rad.

Arm (see :mod:`skygrip_env.robot_spec`): both joints rotate about body +x, so
the end-effector (EE) moves only in the body y-z plane and its body x is the
constant ``ARM_BASE[0] + EE_OFFSET[0]``. In the plane, with ``u`` to the left of
joint 1 and ``w`` below it::

    u = L1 sin(q1) + L2' sin(q1 + q2 + g)
    w = L1 cos(q1) + L2' cos(q1 + q2 + g)

where ``L2'`` and ``g`` fold the y-z part of ``EE_OFFSET`` into link 2
(``g = 0`` for the current bracket, which points straight forward). The UAV
takes what the arm cannot: the x error always, and the y-z error beyond the
arm's joint box.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from skygrip_agents.common.validation import FINITE, errors_as
from skygrip_env import SkyGripError, check_range, quat_to_mat, robot_spec, wrap_angle

__all__ = [
    "IKError",
    "IKResult",
    "arm_correction",
    "forward_kinematics",
    "solve_ik",
    "split_target",
]

_Q_LO, _Q_HI = (float(v) for v in robot_spec.JOINT_RANGE)
_L1 = float(robot_spec.LINK1_LENGTH)
_BASE = tuple(float(v) for v in robot_spec.ARM_BASE)
_OFFSET = tuple(float(v) for v in robot_spec.EE_OFFSET)
# Link 2 from joint 2 to the EE site, in the link-2 frame's (y, z): (e_y, e_z - L2).
_L2 = math.hypot(_OFFSET[1], float(robot_spec.LINK2_LENGTH) - _OFFSET[2])
_GAMMA = math.atan2(_OFFSET[1], float(robot_spec.LINK2_LENGTH) - _OFFSET[2])
_EE_X_BODY = _BASE[0] + _OFFSET[0]  # m, constant: rotations about x keep x
_LIMIT_SLACK = 1e-12  # rad, round-off allowed at the joint limits
_TIE_TOL = 1e-12  # m, candidates this close in distance are ties


class IKError(SkyGripError, ValueError):
    """Invalid input to the arm IK or the target split."""


@dataclass(frozen=True)
class IKResult:
    """Solution of :func:`solve_ik`.

    Attributes:
        q: joint angles (2,), rad, inside ``JOINT_RANGE``.
        reachable: the y-z part of the target is reached within ``tol``
            (the x part is never the arm's job; see ``residual[0]``).
        residual: ``target_body - forward_kinematics(q)`` (3,), m, body frame.
    """

    q: np.ndarray
    reachable: bool
    residual: np.ndarray


def _in_limits(q: float) -> bool:
    return _Q_LO - _LIMIT_SLACK <= q <= _Q_HI + _LIMIT_SLACK


def _clip(q: float) -> float:
    return min(max(q, _Q_LO), _Q_HI)


def _fk_uw(q1: float, q2: float) -> tuple[float, float]:
    """EE in the arm plane (u left, w down from joint 1), m."""
    a = q1 + q2 + _GAMMA
    return (
        _L1 * math.sin(q1) + _L2 * math.sin(a),
        _L1 * math.cos(q1) + _L2 * math.cos(a),
    )


def _vector(value: Sequence[float] | np.ndarray, size: int, name: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in np.asarray(value, dtype=float).reshape(-1))
    except (TypeError, ValueError) as err:
        raise IKError(f"{name}={value!r} is not numeric; expected {size} finite floats") from err
    if len(out) != size or not all(math.isfinite(v) for v in out):
        raise IKError(f"{name}={value!r} is invalid; expected {size} finite floats")
    return out


def forward_kinematics(q: Sequence[float] | np.ndarray) -> np.ndarray:
    """EE position in the body frame, ``p_b = p_arm(q)`` (3,), m, for ``q`` (2,) in rad.

    Same as :func:`skygrip_env.robot_spec.arm_forward_kinematics` (scalar maths,
    a few times faster)::

        p_b = [x_e, base_y + u(q), base_z - w(q)],   x_e = ARM_BASE[0] + EE_OFFSET[0]
    """
    u, w = _fk_uw(float(q[0]), float(q[1]))
    return np.array([_EE_X_BODY, _BASE[1] + u, _BASE[2] - w])


def _exact_solutions(u: float, w: float) -> list[tuple[float, float]]:
    """Both elbow solutions of the unconstrained planar IK (empty when out of reach)."""
    r2 = u * u + w * w
    c2 = (r2 - _L1 * _L1 - _L2 * _L2) / (2.0 * _L1 * _L2)
    if abs(c2) > 1.0 + 1e-9:
        return []
    phi_mag = math.acos(min(max(c2, -1.0), 1.0))
    theta = math.atan2(u, w)
    solutions = []
    for phi in (phi_mag, -phi_mag):
        q1 = wrap_angle(theta - math.atan2(_L2 * math.sin(phi), _L1 + _L2 * math.cos(phi)))
        solutions.append((q1, wrap_angle(phi - _GAMMA)))
    return solutions


def _boundary_candidates(u: float, w: float) -> list[tuple[float, float]]:
    """Candidates for the point of the joint box nearest the target (none exact).

    The minimum of ``|target - fk(q)|`` over the box lies either inside it, at a
    stationary point (the target reached, or the arm stretched / folded and
    pointing at the target), or on an edge. Fixing one joint leaves the EE on a
    circle, whose nearest point is the projection of the target if it lies on
    the allowed arc, else an arc end (a corner of the box).
    """
    candidates = [(a, b) for a in (_Q_LO, _Q_HI) for b in (_Q_LO, _Q_HI)]
    theta = math.atan2(u, w)
    # q2 fixed (edges, and the singular stretched / folded arm): best q1 on the circle.
    for q2 in (_Q_LO, _Q_HI, wrap_angle(-_GAMMA), wrap_angle(math.pi - _GAMMA)):
        if not _in_limits(q2):
            continue
        phi = q2 + _GAMMA
        q1 = wrap_angle(theta - math.atan2(_L2 * math.sin(phi), _L1 + _L2 * math.cos(phi)))
        if _in_limits(q1):
            candidates.append((q1, q2))
    # q1 fixed (edges): link 2 points from the elbow at the target.
    for q1 in (_Q_LO, _Q_HI):
        phi_t = math.atan2(u - _L1 * math.sin(q1), w - _L1 * math.cos(q1))
        q2 = wrap_angle(phi_t - q1 - _GAMMA)
        if _in_limits(q2):
            candidates.append((q1, q2))
    return candidates


def solve_ik(
    target_body: Sequence[float] | np.ndarray,
    q_ref: Sequence[float] | np.ndarray | None = None,
    *,
    tol: float = 1e-9,
) -> IKResult:
    """Closed-form IK of the 2R arm for an EE target in the body frame.

    With ``r^2 = u^2 + w^2`` (target in the arm plane, relative to joint 1)::

        cos(phi) = (r^2 - L1^2 - L2'^2) / (2 L1 L2'),   q2 = +-acos(.) - g
        q1 = atan2(u, w) - atan2(L2' sin(phi), L1 + L2' cos(phi))

    Of the elbow solutions inside ``JOINT_RANGE`` the one nearest ``q_ref``
    (Euclidean, rad) is returned. When none is (target out of reach or behind
    the joint limits) the result is the point of the joint box whose EE is
    nearest the target in the y-z plane (exact, from a finite candidate set;
    ties go to the candidate nearest ``q_ref``) and ``reachable`` is False.

    Args:
        target_body: EE target ``p_target_body`` (3,), m, body frame (FLU).
        q_ref: preferred / current joint angles (2,), rad; default (0, 0).
        tol: y-z distance (m) under which the target counts as reached.

    Returns:
        :class:`IKResult`; ``residual[0]`` is the x error the UAV must take.

    Raises:
        IKError: non-finite or wrongly shaped input, or a negative ``tol``.
    """
    p = _vector(target_body, 3, "target_body")
    ref = (0.0, 0.0) if q_ref is None else _vector(q_ref, 2, "q_ref")
    with errors_as(IKError):
        check_range("tol", tol, 0.0, math.inf)
    u, w = p[1] - _BASE[1], _BASE[2] - p[2]

    def yz_distance(q: tuple[float, float]) -> float:
        fu, fw = _fk_uw(*q)
        return math.hypot(u - fu, w - fw)

    def ref_distance(q: tuple[float, float]) -> float:
        return math.hypot(q[0] - ref[0], q[1] - ref[1])

    exact = [(_clip(q1), _clip(q2)) for q1, q2 in _exact_solutions(u, w) if _in_limits(q1) and _in_limits(q2)]
    exact = [q for q in exact if yz_distance(q) <= tol]
    if exact:
        best = min(exact, key=ref_distance)
    else:
        candidates = [(_clip(a), _clip(b)) for a, b in _boundary_candidates(u, w)]
        scored = [(q, yz_distance(q)) for q in candidates]
        d_min = min(d for _, d in scored)
        best = min((q for q, d in scored if d <= d_min + _TIE_TOL), key=ref_distance)
    q = np.array(best)
    residual = np.asarray(p) - forward_kinematics(q)
    reachable = bool(math.hypot(residual[1], residual[2]) <= tol)
    return IKResult(q=q, reachable=reachable, residual=residual)


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def split_target(
    target_world: Sequence[float] | np.ndarray,
    uav_yaw: float,
    q_nominal: Sequence[float] | np.ndarray = (0.0, 0.0),
    standoff: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Split an EE target into a UAV position setpoint and an arm configuration.

    The paper's ``p_des = p_target + d_offset``: for a level UAV with yaw
    ``psi`` (facing the flower) and the arm at ``q_nominal``, the EE lands on the
    target when::

        p_wb_des = p_target_world - Rz(psi) @ (p_arm(q_nominal) + standoff * e_x)

    ``standoff`` (m, >= 0) backs the UAV off further along its heading, giving
    a staging point from which the EE stops ``standoff`` short of the target
    (approach / recovery); with 0 the EE is on the target. Attitude errors are
    left to :func:`arm_correction`.

    Args:
        target_world: ``p_target_world`` (3,), m.
        uav_yaw: desired UAV yaw ``psi``, rad (about world z; 0 faces world +x).
        q_nominal: arm configuration (2,), rad, inside ``JOINT_RANGE``.
        standoff: extra back-off along the heading, m.

    Returns:
        ``(p_wb_des (3,), q_des (2,))``, m and rad; ``q_des`` equals ``q_nominal``.

    Raises:
        IKError: non-finite input, ``q_nominal`` outside ``JOINT_RANGE`` or a
            negative ``standoff``.
    """
    p_target_world = np.asarray(_vector(target_world, 3, "target_world"))
    (yaw,) = _vector([uav_yaw], 1, "uav_yaw")
    q_des = np.asarray(_vector(q_nominal, 2, "q_nominal"))
    with errors_as(IKError, "JOINT_RANGE, rad"):
        for i, q in enumerate(q_des):
            check_range(f"q_nominal[{i}]", q, _Q_LO, _Q_HI)
    with errors_as(IKError, "m"):
        check_range("standoff", standoff, 0.0, FINITE)
    p_ee_body = forward_kinematics(q_des) + np.array([standoff, 0.0, 0.0])
    return p_target_world - _rot_z(yaw) @ p_ee_body, q_des


def arm_correction(
    target_world: Sequence[float] | np.ndarray,
    uav_pos: Sequence[float] | np.ndarray,
    uav_quat: Sequence[float] | np.ndarray,
    q_ref: Sequence[float] | np.ndarray | None = None,
) -> np.ndarray:
    """Arm angles that put the EE on the target from the UAV's actual pose.

    The target goes into the body frame with the full attitude, then through
    :func:`solve_ik`::

        p_target_body = R_wb.T @ (p_target_world - p_wb)

    Args:
        target_world: ``p_target_world`` (3,), m.
        uav_pos: ``p_wb`` (3,), m, world.
        uav_quat: attitude ``R_wb`` (body -> world) as a quaternion (w, x, y, z), normalized
            here (:func:`skygrip_env.quat_to_mat`).
        q_ref: current joint angles (2,), rad, for the elbow choice; default (0, 0).

    Returns:
        ``q_des`` (2,), rad, inside ``JOINT_RANGE``; the nearest reachable
        configuration when the target is out of the arm's reach.
    """
    p_wb = np.asarray(_vector(uav_pos, 3, "uav_pos"))
    p_target_world = np.asarray(_vector(target_world, 3, "target_world"))
    with errors_as(IKError):  # a zero quaternion has no attitude
        R_wb = quat_to_mat(_vector(uav_quat, 4, "uav_quat"))
    return solve_ik(R_wb.T @ (p_target_world - p_wb), q_ref).q
