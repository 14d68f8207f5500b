"""Physical figures of the SkyGrip aerial manipulator and its flight stack.

This module is the single source of truth for the robot: the MJCF builder,
the environment's inner loops and the agents' internal models all read it.

Frames: world z up; body frame FLU (x forward, y left, z up). SI units.

Arm geometry (both joints rotate about body +x, the arm hangs under the body)::

    p_arm(q) = j1 + Rx(q1) @ ([0, 0, -L1] + Rx(q2) @ ([0, 0, -L2] + ee_offset))

with ``j1 = ARM_BASE``, ``L1 = LINK1_LENGTH``, ``L2 = LINK2_LENGTH`` and
``ee_offset = EE_OFFSET`` (the L-shaped bracket that carries the phased-array
plate forward of the arm tip). At q = 0 the arm hangs straight down.
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81  # m/s^2

# --- airframe -------------------------------------------------------------
BODY_MASS = 0.90  # kg, airframe + battery + electronics
BODY_INERTIA = (0.0037, 0.0050, 0.0086)  # kg m^2, diagonal, body frame
BODY_HALF_SIZE = (0.06, 0.05, 0.025)  # m, collision box of the central frame

# --- rotors (X layout) ----------------------------------------------------
# Order: front-left, front-right, rear-right, rear-left.
ROTOR_POSITIONS = np.array(
    [
        [0.105, 0.0825, 0.02],
        [0.105, -0.0825, 0.02],
        [-0.105, -0.0825, 0.02],
        [-0.105, 0.0825, 0.02],
    ]
)  # m, body frame
# Reaction yaw torque about body +z per newton of thrust (sign = spin direction).
ROTOR_YAW_SIGNS = np.array([-1.0, 1.0, -1.0, 1.0])
ROTOR_YAW_COEFF = 0.016  # m (torque/thrust)
ROTOR_MAX_THRUST = 7.0  # N per rotor
ROTOR_TIME_CONSTANT = 0.03  # s, first-order motor lag
ROTOR_RADIUS = 0.0635  # m (5-inch propeller), visual + collision

# --- arm ------------------------------------------------------------------
ARM_BASE = np.array([0.0, 0.0, -0.04])  # m, joint 1 in the body frame
LINK1_LENGTH = 0.13  # m
LINK2_LENGTH = 0.12  # m
LINK1_MASS = 0.095  # kg
LINK2_MASS = 0.03  # kg (link + bracket + camera + plate)
EE_OFFSET = np.array([0.16, 0.0, 0.0])  # m, tip -> end-effector site, tip frame
# Phased-array plate (half sizes, tip frame): its front face is centred on the end-effector site.
PLATE_HALF_SIZE = (0.004, 0.025, 0.025)  # m
CAMERA_OFFSET = np.array([0.04, 0.0, 0.0])  # m, tip -> camera, looking along +x
JOINT_RANGE = (-1.6, 1.6)  # rad, both joints
JOINT_DAMPING = (0.37, 0.24)  # N m s / rad
SERVO_KP = (8.0, 5.0)  # N m / rad
SERVO_TORQUE = (0.6, 0.4)  # N m

# --- camera (RealSense-like) ---------------------------------------------
CAMERA_FOVY = 58.0  # deg
CAMERA_NEAR = 0.1  # m, depth below this is invalid
CAMERA_FAR = 5.0  # m, depth beyond this is invalid

TOTAL_MASS = BODY_MASS + LINK1_MASS + LINK2_MASS  # kg
HOVER_THRUST = TOTAL_MASS * GRAVITY  # N

# --- PX4-like interface scaling (actions are in [-1, 1]) --------------------
MAX_COLLECTIVE_THRUST = 4 * ROTOR_MAX_THRUST  # N, a[0] = +1
MAX_BODY_RATES = np.array([4.0, 4.0, 2.0])  # rad/s, roll/pitch/yaw rate at |a| = 1
MAX_VELOCITY = np.array([2.0, 2.0, 1.0])  # m/s, velocity mode at |a| = 1
MAX_YAW_RATE = 2.0  # rad/s, velocity mode
# Closed-loop body-rate response of the env's rate loop, approximately first order.
RATE_TIME_CONSTANT = 0.05  # s
RATE_SETTLING_TIME = 0.3  # s, rate step response within 5% of the setpoint (tests check it)

# --- aerodynamic drag: F = -(c1 + c2 |v_rel|) v_rel ---------------------------
DRAG_LINEAR = 0.10  # N s / m
DRAG_QUADRATIC = 0.05  # N s^2 / m^2


def rot_x(angle: float) -> np.ndarray:
    """Rotation matrix about +x by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def arm_forward_kinematics(q: np.ndarray) -> np.ndarray:
    """End-effector position in the body frame (m) for joint angles ``q`` (rad)."""
    q1, q2 = float(q[0]), float(q[1])
    tip = np.array([0.0, 0.0, -LINK2_LENGTH]) + EE_OFFSET
    return ARM_BASE + rot_x(q1) @ (np.array([0.0, 0.0, -LINK1_LENGTH]) + rot_x(q2) @ tip)


def thrust_to_action(thrust: float) -> float:
    """Rates-mode action a[0] that commands a collective ``thrust`` (N)."""
    return 2.0 * thrust / MAX_COLLECTIVE_THRUST - 1.0


# Camera axes in the tip frame (MuJoCo convention: the camera looks along its -z, +y up).
CAMERA_AXES_IN_TIP = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # columns x, y, z


def tip_pose_in_body(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arm-tip frame in the body frame: (position m, rotation R_body_tip) for joints ``q`` (rad)."""
    q1, q2 = float(q[0]), float(q[1])
    link2 = rot_x(q2) @ np.array([0.0, 0.0, -LINK2_LENGTH])
    pos = ARM_BASE + rot_x(q1) @ (np.array([0.0, 0.0, -LINK1_LENGTH]) + link2)
    return pos, rot_x(q1 + q2)


def camera_pose_in_body(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arm camera in the body frame: (position m, rotation R_body_cam, MuJoCo camera axes)."""
    tip_pos, r_body_tip = tip_pose_in_body(q)
    return tip_pos + r_body_tip @ CAMERA_OFFSET, r_body_tip @ CAMERA_AXES_IN_TIP


def camera_intrinsics(width: int, height: int, fovy_deg: float = CAMERA_FOVY) -> np.ndarray:
    """Pinhole matrix K (3, 3) of a MuJoCo camera: square pixels, principal point at the centre."""
    f = 0.5 * height / np.tan(np.radians(fovy_deg) / 2)
    return np.array([[f, 0.0, width / 2], [0.0, f, height / 2], [0.0, 0.0, 1.0]])
