"""From a detection and the depth image to a flower in the world frame.

Frames (``T_ab`` maps b-coordinates to a-coordinates):

* world ``w``: z up; the UAV pose ``(p_wb, q_wb)`` and the arm angles ``q`` are read from
  the observation's ``state`` (fields ``uav_pos``, ``uav_quat`` wxyz and ``arm_q`` of
  :func:`skygrip_env.state_layout`; every obs mode has them at the same place);
* body ``b``: FLU; the arm camera's pose in it, ``T_bc``, is the arm's forward
  kinematics :func:`skygrip_env.robot_spec.camera_pose_in_body`;
* camera ``c``: MuJoCo's convention, looking along -z with +x right and +y up.

Pinhole model with ``K`` = :func:`skygrip_env.robot_spec.camera_intrinsics`, pixel
``(u, v)`` from the top-left (v down) and ``depth`` = distance along the optical
axis (m), i.e. ``depth = -z_c``::

    u = cx + fx * x_c / depth,    v = cy - fy * y_c / depth.

:func:`localize` turns a :class:`~skygrip_agents.perception.detection.Detection` into a
:class:`FlowerObservation`: a robust depth of the seed disc (median over the valid
pixels inside the disc, then MAD trimming; 0 = no return is ignored), the disc
centre deprojected to the world, and the facing normal from a least-squares
plane (SVD) through the deprojected head pixels, oriented towards the camera.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from skygrip_agents.common.settings import Check, Settings, flag, integer, real, setting
from skygrip_agents.common.validation import check_real
from skygrip_agents.perception.detection import Detection
from skygrip_env import ConfigError, quat_to_mat, scene, state_layout
from skygrip_env import robot_spec as spec

# The pose fields lead the state vector in every obs mode: the rgbd layout reads any of them.
_LAYOUT = state_layout("rgbd")
_MAD_TO_STD = 1.4826


@dataclasses.dataclass(frozen=True)
class FlowerObservation:
    """One flower seen in one frame, world frame, SI units.

    Attributes:
        position: pollination point (front face of the seed disc, at its centre), m.
        normal: facing normal from the plane fit (unit, towards the camera).
        normal_horizontal: ``normal`` projected on the horizontal plane (unit);
            sunflowers here face horizontally, so this is usually the better estimate.
        disc_radius: seed-disc radius, m.
        confidence: in [0, 1]: detection score x fraction of disc pixels with valid depth.
        range: distance camera -> pollination point, m.
        depth: the disc's depth along the optical axis, m.
        normal_valid: False when too few depth points supported a plane fit (the
            normal then points back along the viewing ray).
        detection: the image detection it came from.
    """

    position: np.ndarray
    normal: np.ndarray
    normal_horizontal: np.ndarray
    disc_radius: float
    confidence: float
    range: float
    depth: float
    normal_valid: bool
    detection: Detection


def _check_offset(name: str, offset) -> None:
    if not (isinstance(offset, tuple) and len(offset) == 2):
        raise ConfigError(f"{name}={offset!r} is not allowed; give (du, dv) in [0, 1] px")
    for i, x in enumerate(offset):
        check_real(f"{name}[{i}]", x, 0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class LocalizerSettings(Settings):
    """How :func:`localize` reads the depth image.

    ``depth_sample_offset``: the env's arm camera renders without multisampling, so a depth
    pixel samples its centre; depth read from a 4x multisampled buffer keeps one sample per
    pixel, measured at (0.375, 0.875) with Mesa (EGL on the CPU).
    """

    disc_shrink: float = setting(0.8, real(0.1, 1.0), "depth is read inside the disc ellipse scaled by this")
    mad_k: float = setting(3.0, real(1.0, 10.0), "depth samples beyond mad_k robust std from the median drop")
    min_mad: float = setting(0.002, real(0.0, 0.1), "m, floor of that robust std")
    head_scale: float = setting(2.2, real(1.0, 3.0), "the normal's plane fits pixels in the disc ellipse scaled "
                                                     "by this (petals reach ~2.4)")
    min_plane_points: int = setting(12, integer(3, 10000), "fewest depth points for a plane fit")
    area_weighted: bool = setting(True, flag(), "refine the disc centre as the area-weighted centroid of its "
                                                "pixels cut with the plane")
    face_tolerance: float = setting(0.0015, real(0.0, 0.1), "m, smallest depth tolerance of a disc-face pixel")
    refine_min_radius: float = setting(8.0, real(0.0, 1e4), "px, discs this large pick face pixels by depth; "
                                                            "smaller ones use the whole ellipse")
    depth_sample_offset: tuple[float, float] = setting((0.5, 0.5), Check("(du, dv) in [0, 1] px",
                                                                         _check_offset),
                                                       "px from a pixel's top-left corner, where depth samples")


def camera_pose_in_world(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(p_wc, R_wc)`` of the arm camera (MuJoCo camera axes) from an observation's ``state``."""
    state = np.asarray(state, dtype=float)
    r_wb = quat_to_mat(state[_LAYOUT.uav_quat])
    p_bc, r_bc = spec.camera_pose_in_body(state[_LAYOUT.arm_q])
    return state[_LAYOUT.uav_pos] + r_wb @ p_bc, r_wb @ r_bc


def deproject_camera(u: np.ndarray, v: np.ndarray, depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Camera-frame points (..., 3), m, of pixels ``(u, v)`` with ``depth`` along the optical axis."""
    u, v, depth = np.asarray(u, float), np.asarray(v, float), np.asarray(depth, float)
    x = (u - K[0, 2]) / K[0, 0] * depth
    y = -(v - K[1, 2]) / K[1, 1] * depth
    return np.stack([x, y, -depth], axis=-1)


def deproject(u: float, v: float, depth: float, state: np.ndarray, K: np.ndarray) -> np.ndarray:
    """World point (3,), m, seen at pixel ``(u, v)`` with ``depth`` (m, along the optical axis)."""
    p_wc, r_wc = camera_pose_in_world(state)
    return p_wc + r_wc @ deproject_camera(u, v, depth, K)


def project(point_world: np.ndarray, state: np.ndarray, K: np.ndarray) -> tuple[float, float, float]:
    """``(u, v, depth)`` of a world point: pixel (px, top-left origin) and depth along the axis (m).

    ``depth <= 0`` means the point is behind the camera (u, v are then meaningless).
    """
    p_wc, r_wc = camera_pose_in_world(state)
    x, y, z = r_wc.T @ (np.asarray(point_world, dtype=float) - p_wc)
    depth = -z
    if abs(depth) < 1e-12:
        return math.nan, math.nan, 0.0
    return K[0, 2] + K[0, 0] * x / depth, K[1, 2] - K[1, 1] * y / depth, float(depth)


def robust_depth(values: np.ndarray, mad_k: float = 3.0, min_mad: float = 0.002) -> tuple[float, int]:
    """(median of the inliers, their count) of depth samples; 0 and non-finite mean no return.

    Inliers lie within ``mad_k`` robust std (1.4826 MAD, at least ``min_mad``) of the median.
    Returns ``(nan, 0)`` when no sample is valid.
    """
    z = np.asarray(values, dtype=float).ravel()
    z = z[np.isfinite(z) & (z > 0.0)]
    if z.size == 0:
        return math.nan, 0
    med = float(np.median(z))
    std = max(_MAD_TO_STD * float(np.median(np.abs(z - med))), min_mad)
    inliers = z[np.abs(z - med) <= mad_k * std]
    return float(np.median(inliers)), int(inliers.size)


def _ellipse_pixels(det: Detection, scale: float, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Pixel indices (rows, cols) whose centres lie inside the detection's ellipse x ``scale``."""
    major, minor = det.axes
    a, b = max(scale * major, 0.75), max(scale * minor, 0.75)
    reach = a + 1.0
    height, width = shape
    c0, c1 = max(int(det.u - reach), 0), min(int(det.u + reach) + 1, width)
    r0, r1 = max(int(det.v - reach), 0), min(int(det.v + reach) + 1, height)
    if c0 >= c1 or r0 >= r1:
        return np.empty(0, np.intp), np.empty(0, np.intp)
    cols, rows = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
    du, dv = cols + 0.5 - det.u, rows + 0.5 - det.v
    ca, sa = math.cos(det.angle), math.sin(det.angle)
    x, y = ca * du + sa * dv, -sa * du + ca * dv
    inside = (x / a) ** 2 + (y / b) ** 2 <= 1.0
    return rows[inside], cols[inside]


def fit_plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares plane through ``points`` (N, 3): (centroid, unit normal, singular values)."""
    centroid = points.mean(axis=0)
    _, sv, vt = np.linalg.svd(points - centroid, full_matrices=False)
    return centroid, vt[-1], sv


def localize(detection: Detection, depth: np.ndarray, state: np.ndarray, K: np.ndarray,
             settings: LocalizerSettings = LocalizerSettings()) -> FlowerObservation | None:
    """The world-frame flower behind ``detection``, or None without valid depth on its disc.

    Args:
        detection: the seed disc in the image.
        depth: metric depth image (H, W) or (H, W, 1), m along the optical axis, 0 = no return.
        state: the rgbd observation's ``state`` vector (26,) (UAV pose and arm angles).
        K: camera intrinsics (3, 3), :func:`skygrip_env.robot_spec.camera_intrinsics`.
        settings: see :class:`LocalizerSettings`.
    """
    s = settings
    depth = np.asarray(depth)
    if depth.ndim == 3:
        depth = depth[..., 0]
    rows, cols = _ellipse_pixels(detection, s.disc_shrink, depth.shape)
    if rows.size == 0:
        return None
    disc_depth = depth[rows, cols]
    z, n_inliers = robust_depth(disc_depth, s.mad_k, s.min_mad)
    if n_inliers == 0:
        return None
    p_wc, r_wc = camera_pose_in_world(state)
    point_c = deproject_camera(detection.u, detection.v, z, K)
    disc_radius = detection.radius * z / K[1, 1]
    normal_c, normal_valid = _fit_normal(detection, depth, z, disc_radius, point_c, K, s)
    if normal_valid and s.area_weighted:
        refined = _disc_centre_on_plane(detection, depth, normal_c, K, s)
        if refined is not None:
            point_c, z = refined, float(-refined[2])
    position = p_wc + r_wc @ point_c
    normal = r_wc @ normal_c
    horizontal = _horizontal(normal)
    if horizontal is None:  # a normal pointing straight up or down: use the way back to the camera
        horizontal = _horizontal(r_wc[:, 2])
        horizontal = np.array([1.0, 0.0, 0.0]) if horizontal is None else horizontal
    confidence = detection.score * n_inliers / rows.size
    return FlowerObservation(
        position=position, normal=normal, normal_horizontal=horizontal, disc_radius=float(disc_radius),
        confidence=float(np.clip(confidence, 0.0, 1.0)), range=float(np.linalg.norm(point_c)),
        depth=float(z), normal_valid=normal_valid, detection=detection)


def _disc_centre_on_plane(det: Detection, depth: np.ndarray, normal_c: np.ndarray, K: np.ndarray,
                          s: LocalizerSettings) -> np.ndarray | None:
    """Camera-frame centre of the disc face: area-weighted mean of its pixels on its plane.

    Two biases of the image centroid are removed here. A slanted disc's near half
    covers more pixels than its far half, and at an angle the dark region also
    holds the disc's side wall (the seed disc is a 12 mm thick cylinder). So, for
    discs of at least ``refine_min_radius`` px, the face pixels are picked by depth
    (within a robust tolerance of the face plane: normal ``normal_c``, offset =
    median of ``-n . X``; the wall and petals lie behind it); each pixel's ray is
    cut with the plane, and the cut points are averaged with weights equal to the
    pixels' footprints on the plane (~ depth^3).
    """
    by_depth = det.radius >= s.refine_min_radius
    rows, cols = _ellipse_pixels(det, 1.15 if by_depth else 1.0, depth.shape)
    z = depth[rows, cols].astype(float)
    valid = z > 0.0
    if valid.sum() < 3:
        return None
    du, dv = s.depth_sample_offset
    ones = np.ones(int(valid.sum()))
    rays = deproject_camera(cols[valid] + du, rows[valid] + dv, ones, K)  # where the depth was sampled
    along = rays @ normal_c  # < 0: the normal faces the camera
    if np.any(along > -1e-3):  # grazing view: no reliable plane cut
        return None
    offsets = -along * z[valid]  # distance of each point's plane (normal n) from the camera
    if not by_depth:  # the pixels were picked by colour, which samples the pixel centres
        rays = deproject_camera(cols[valid] + 0.5, rows[valid] + 0.5, ones, K)
        along = rays @ normal_c
    offset = float(np.median(offsets))
    residual = offsets - offset
    tol = max(s.face_tolerance, s.mad_k * _MAD_TO_STD * float(np.median(np.abs(residual))))
    face = np.abs(residual) <= tol if by_depth else np.ones(residual.shape, dtype=bool)
    if face.sum() < 3:
        return None
    offset = float(offsets[face].mean())
    lam = offset / -along[face]
    weights = lam ** 3
    return (weights[:, None] * lam[:, None] * rays[face]).sum(axis=0) / weights.sum()


def _horizontal(vector: np.ndarray) -> np.ndarray | None:
    flat = np.array([vector[0], vector[1], 0.0])
    norm = np.linalg.norm(flat)
    return flat / norm if norm > 1e-6 else None


def _fit_normal(det: Detection, depth: np.ndarray, z_disc: float, disc_radius: float,
                point_c: np.ndarray, K: np.ndarray, s: LocalizerSettings) -> tuple[np.ndarray, bool]:
    """Camera-frame facing normal (unit, towards the camera) from a plane through the head pixels."""
    towards_camera = -point_c / np.linalg.norm(point_c)
    rows, cols = _ellipse_pixels(det, s.head_scale, depth.shape)
    z = depth[rows, cols].astype(float)
    # Keep the head: within a head radius (plus noise) of the disc's depth; drops the background.
    head_radius = disc_radius / scene.DISC_FRACTION
    keep = (z > 0.0) & (np.abs(z - z_disc) <= 1.1 * head_radius + 0.01 * z_disc * z_disc + 0.005)
    if keep.sum() < s.min_plane_points:
        return towards_camera, False
    du, dv = s.depth_sample_offset
    points = deproject_camera(cols[keep] + du, rows[keep] + dv, z[keep], K)
    centroid, normal, sv = fit_plane(points)
    residual = np.abs((points - centroid) @ normal)
    limit = max(s.mad_k * _MAD_TO_STD * float(np.median(residual)), s.min_mad)
    inliers = residual <= limit
    if inliers.sum() >= s.min_plane_points and inliers.sum() < len(points):
        centroid, normal, sv = fit_plane(points[inliers])
    if sv[1] < 1e-9 or sv[2] > 0.5 * sv[1]:  # points on a line, or no plane at all
        return towards_camera, False
    if normal @ towards_camera < 0.0:
        normal = -normal
    return normal, True
