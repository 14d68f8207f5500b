"""Frames and poses: quaternions (wxyz, MuJoCo's order), yaw, and the standoff geometry.

World frame z up, body frame FLU, SI units. One implementation of each, used by
the envs, the agents and the tools.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from skygrip_env import robot_spec as spec
from skygrip_env import scene
from skygrip_env.errors import ConfigError


def quat_to_mat(quat_wxyz: Sequence[float] | np.ndarray) -> np.ndarray:
    """Rotation matrix ``R`` (3, 3) of a quaternion (w, x, y, z); normalized first.

    A zero or non-finite quaternion raises :class:`~skygrip_env.ConfigError`.
    """
    qw, qx, qy, qz = (float(c) for c in quat_wxyz)
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if not n >= 1e-12:  # also NaN
        raise ConfigError(f"quat_wxyz={list(quat_wxyz)!r} has no direction; expected a unit quaternion")
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    return np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
        [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
        [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)],
    ])


def yaw_of_quat(quat_wxyz: Sequence[float] | np.ndarray) -> float:
    """Yaw (rad, about world z) of a quaternion (w, x, y, z), Z-Y-X convention."""
    w, x, y, z = quat_wxyz
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def wrap_angle(angle: float) -> float:
    """``angle`` (rad) into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_quat(yaw: float, roll: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    """Quaternion wxyz of the Z-Y-X (yaw, pitch, roll) Euler angles, rad."""
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def facing_yaw(normal: np.ndarray) -> float:
    """Yaw (rad) at which the vehicle's body x looks against a flower's facing ``normal``."""
    return math.atan2(-normal[1], -normal[0])


def standoff_uav_pos(target: np.ndarray, yaw: float, arm_q=(0.0, 0.0)) -> np.ndarray:
    """UAV position (world, m) that puts the end-effector on ``target`` when level at ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(target) - rz @ spec.arm_forward_kinematics(np.asarray(arm_q))


def pollination_point(disc_center: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """World position (m) of the centre of a seed disc's front face: the pollination point."""
    return np.asarray(disc_center) + scene.DISC_FRONT * np.asarray(normal)


def head_clearance(ee: np.ndarray, heads) -> float:
    """Signed distance (m) from ``ee`` to the nearest flower head.

    ``heads``: (front-face centre, unit facing normal, radius) per head, world frame.

    Each head is taken as a solid disc of the head's radius, from the seed disc's
    front face back to the sepal's back (``scene.HEAD_DEPTH``). In front of it the
    distance is along the facing normal; beside or behind it, to its surface;
    inside it, minus the depth behind the front face (negative = touching or
    through the head). Plain floats: a few microseconds per step for four flowers.
    """
    best = math.inf
    depth = scene.HEAD_DEPTH
    x, y, z = float(ee[0]), float(ee[1]), float(ee[2])
    for (fx, fy, fz), (nx, ny, nz), radius in heads:
        rx, ry, rz = x - fx, y - fy, z - fz
        axial = rx * nx + ry * ny + rz * nz
        lx, ly, lz = rx - axial * nx, ry - axial * ny, rz - axial * nz
        beside = math.sqrt(lx * lx + ly * ly + lz * lz) - radius
        outside = axial if axial > 0.0 else (-depth - axial if axial < -depth else 0.0)
        if beside <= 0.0 and outside == 0.0:
            clearance = axial  # inside the head: how far behind its front face
        else:
            clearance = math.hypot(max(beside, 0.0), outside)
        best = min(best, clearance)
    return best


# The plate's eight corners in the end-effector site's frame (the site is the centre of its
# front face; the tip frame's x is the plate's normal).
_PLATE_CORNERS = np.array([(x, y, z) for x in (0.0, -2.0 * spec.PLATE_HALF_SIZE[0])
                           for y in (-spec.PLATE_HALF_SIZE[1], spec.PLATE_HALF_SIZE[1])
                           for z in (-spec.PLATE_HALF_SIZE[2], spec.PLATE_HALF_SIZE[2])])


def plate_clearance(ee: np.ndarray, ee_rotation: np.ndarray, heads) -> float:
    """Smallest :func:`head_clearance` (m) of the end-effector plate's eight corners.

    ``ee``: the end-effector site (world); ``ee_rotation``: its 3x3 rotation (world from
    site, MuJoCo's ``site_xmat`` reshaped). The plate is 5 cm square: tilted, or beside a
    head, a corner is nearer the flower than the site at its face's centre.
    """
    corners = np.asarray(ee) + _PLATE_CORNERS @ np.asarray(ee_rotation).reshape(3, 3).T
    return min(head_clearance(c, heads) for c in corners)
