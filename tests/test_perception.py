"""Perception: detection on rendered frames, deprojection round trip, fusion over time."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

import skygrip_env  # noqa: F401  (registers the SkyGrip-* ids)
from skygrip_agents.perception import (
    ClassicalDetector,
    ClassicalDetectorSettings,
    Detection,
    DetectorUnavailableError,
    FlowerObservation,
    LocalizerSettings,
    Perception,
    TargetTracker,
    TrackerSettings,
    camera_pose_in_world,
    deproject,
    localize,
    make_detector,
    project,
    robust_depth,
)
from skygrip_env import CameraRig, ConfigError
from skygrip_env import robot_spec as spec

_W, _H = 160, 120
_K = spec.camera_intrinsics(_W, _H)


@pytest.fixture(scope="module")
def rig():
    r = CameraRig(num_flowers=2)
    yield r
    r.env.close()


@pytest.fixture(scope="module")
def clean_rig():
    r = CameraRig(num_flowers=1, depth_noise_std=0.0, depth_missing_prob=0.0)
    yield r
    r.env.close()


# ------------------------------------------------------------------ detection
@pytest.mark.parametrize("seed, distance, azimuth, roll, q, off", [
    (0, 0.35, 0.0, 0.0, (0.0, 0.0), (0.0, 0.0)),
    (1, 0.6, 0.5, 0.2, (0.3, -0.2), (0.15, -0.1)),
    (2, 1.2, -0.7, -0.25, (-0.5, 0.4), (-0.2, 0.1)),
    (3, 2.5, 0.3, 0.1, (0.6, 0.2), (0.1, 0.15)),
])
def test_detector_finds_the_flower(rig, seed, distance, azimuth, roll, q, off):
    obs, p, _ = rig.view_flower(seed, distance, azimuth, roll, q, off)
    u, v, depth = project(p, obs["state"], _K)
    assert 0 < u < _W and 0 < v < _H and depth > 0
    detections = make_detector("classical").detect(obs["rgb"])
    near = [d for d in detections if math.hypot(d.u - u, d.v - v) <= 3.0]
    assert len(near) == 1, (detections, (u, v))
    det = near[0]
    assert 0.5 <= det.score <= 1.0
    x, y, w, h = det.bbox
    assert x <= det.u <= x + w and y <= det.v <= y + h
    # Expected disc radius in px (semi-major axis): disc radius x f / depth.
    radius = rig.raw.model.geom_size[rig.raw.model.geom("flower0_disc").id, 0]
    assert det.radius == pytest.approx(radius * _K[1, 1] / depth, rel=0.35, abs=1.0)


def test_no_detection_on_walls_and_yellow_distractors(rig):
    rig.env.reset(seed=5)
    m, d = rig.raw.model, rig.raw.data
    detector = ClassicalDetector()
    frames = 0
    for g in range(m.ngeom):
        name = m.geom(g).name or ""
        if "tag" not in name and "leaf" not in name:
            continue
        target = d.geom_xpos[g].copy()
        for distance in (0.3, 0.8):
            cam = target + np.array([0.0, -np.sign(target[1]) * distance, 0.05])
            obs = rig.look(cam, target, roll=0.1)
            petal, _ = detector.masks(obs["rgb"])
            assert petal.any(), f"{name} should be in view"  # the distractor is seen ...
            assert detector.detect(obs["rgb"]) == [], name  # ... and rejected
            frames += 1
    assert frames >= 8
    # Walls seen from 0.5 m: flowers stand within |x| <= 2.2 m, behind the camera.
    for cam, target in (((2.5, 0.3, 1.5), (3.0, 0.3, 1.4)), ((-2.5, -0.5, 1.2), (-3.0, -0.9, 1.0))):
        obs = rig.look(np.array(cam), np.array(target))
        assert detector.detect(obs["rgb"]) == []


def test_detector_settings_are_validated():
    with pytest.raises(ConfigError, match="min_ring_coverage"):
        ClassicalDetectorSettings(min_ring_coverage=1.5)
    with pytest.raises(ConfigError, match="petal_hue"):
        ClassicalDetectorSettings(petal_hue=(40, 17))
    with pytest.raises(ConfigError, match="ring_scales"):
        ClassicalDetector(ring_scales=(0.5,))
    with pytest.raises(ConfigError, match="uint8"):
        ClassicalDetector().detect(np.zeros((12, 16), np.float32))


def test_make_detector_kinds(rig):
    assert isinstance(make_detector("classical"), ClassicalDetector)
    with pytest.raises(ConfigError, match="choose one of"):
        make_detector("yolo")
    # The learned detector ships with the package (weights in skygrip_agents/perception/weights/, torch a
    # test dependency): it must build, not raise DetectorUnavailableError, and must find the flower.
    from skygrip_agents.perception import PACKAGED_WEIGHTS, LearnedDetector

    assert PACKAGED_WEIGHTS.is_file(), PACKAGED_WEIGHTS
    learned = make_detector("learned")
    assert isinstance(learned, LearnedDetector)
    obs, p, _ = rig.view_flower(0, 0.35, 0.0, 0.0, (0.0, 0.0), (0.0, 0.0))
    u, v, _ = project(p, obs["state"], _K)
    assert any(math.hypot(d.u - u, d.v - v) <= 3.0 for d in learned.detect(obs["rgb"]))
    assert isinstance(Perception(detector="learned").detector, LearnedDetector)
    # A missing weights file is reported as the detector being unavailable.
    with pytest.raises(DetectorUnavailableError, match="weights"):
        make_detector("learned", weights="/nonexistent/center_net.pt")


# ------------------------------------------------------------------ localization
_POSES = [  # (roll, q1, q2, extra pitch of the look point)
    (0.0, 0.0, 0.0), (0.3, 0.5, -0.3), (-0.25, -0.8, 0.6), (0.1, 1.2, -1.0),
]


@pytest.mark.parametrize("roll, q1, q2", _POSES)
def test_camera_pose_matches_mujoco(clean_rig, roll, q1, q2):
    clean_rig.env.reset(seed=0)
    obs = clean_rig.look(np.array([0.3, -0.2, 1.4]), np.array([1.5, 0.4, 1.0]), roll, (q1, q2))
    p_wc, r_wc = camera_pose_in_world(obs["state"])
    d = clean_rig.raw.data
    np.testing.assert_allclose(p_wc, d.cam_xpos[clean_rig.cam_id], atol=1e-6)
    np.testing.assert_allclose(r_wc, d.cam_xmat[clean_rig.cam_id].reshape(3, 3), atol=1e-6)


@pytest.mark.parametrize("roll, q1, q2", _POSES)
def test_project_deproject_round_trip(clean_rig, roll, q1, q2):
    obs, p, _ = clean_rig.view_flower(1, 0.7, 0.4, roll, (q1, q2), off=(0.1, -0.05))
    state = obs["state"]
    u, v, depth = project(p, state, _K)
    np.testing.assert_allclose(deproject(u, v, depth, state, _K), p, atol=1e-9)
    # Against the render: the noiseless depth at a pixel deprojects onto the surface MuJoCo hits.
    m, d = clean_rig.raw.model, clean_rig.raw.data
    cam = d.cam_xpos[clean_rig.cam_id].copy()
    groups = np.array([1, 0, 1, 0, 0, 0], np.uint8)
    du, dv = LocalizerSettings().depth_sample_offset
    for col, row in ((int(u), int(v)), (int(u) + 3, int(v) - 2), (20, 100), (140, 15)):
        z = float(obs["depth"][row, col, 0])
        assert z > 0
        point = deproject(col + du, row + dv, z, state, _K)
        hit = mujoco.mj_ray(m, d, cam, point - cam, groups, 1, -1, np.array([-1], np.int32))
        assert abs(hit - 1.0) * np.linalg.norm(point - cam) < 1e-3  # within 1 mm


def test_robust_depth_ignores_holes_and_outliers():
    rng = np.random.default_rng(0)
    z = 1.0 + rng.normal(0.0, 0.002, 200)
    z[:20] = 0.0  # no return
    z[20:30] = 4.0  # background through a gap
    value, count = robust_depth(z)
    assert value == pytest.approx(1.0, abs=1e-3)
    assert 150 <= count <= 170
    assert math.isnan(robust_depth(np.zeros(5))[0])


@pytest.mark.parametrize("distance, azimuth, tol", [(0.4, 0.0, 0.005), (0.6, 0.6, 0.005), (1.5, -0.4, 0.02)])
def test_localize_pollination_point_and_normal(rig, distance, azimuth, tol):
    obs, p, n = rig.view_flower(4, distance, azimuth, 0.15, (0.2, -0.1), off=(0.05, 0.05))
    det = make_detector("classical").detect(obs["rgb"])[0]
    seen = localize(det, obs["depth"], obs["state"], _K)
    assert isinstance(seen, FlowerObservation)
    assert np.linalg.norm(seen.position - p) < tol
    assert seen.normal_valid and math.degrees(math.acos(np.clip(seen.normal @ n, -1, 1))) < 5.0
    assert seen.normal_horizontal[2] == 0.0 and seen.normal_horizontal @ n > math.cos(math.radians(3))
    radius = rig.raw.model.geom_size[rig.raw.model.geom("flower0_disc").id, 0]
    assert seen.disc_radius == pytest.approx(radius, rel=0.3)
    assert seen.range == pytest.approx(distance, rel=0.05)
    assert 0.0 < seen.confidence <= 1.0


def test_localize_without_depth_returns_none():
    det = Detection(center=(80.0, 60.0), radius=5.0, score=0.9, bbox=(75, 55, 10, 10))
    state = np.zeros(26)
    state[3] = 1.0
    assert localize(det, np.zeros((_H, _W, 1), np.float32), state, _K) is None


# ------------------------------------------------------------------ fusion
def _observation(position, normal=(1.0, 0.0, 0.0), distance=1.0, confidence=0.9) -> FlowerObservation:
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    flat = np.array([n[0], n[1], 0.0]) / np.linalg.norm(n[:2])
    det = Detection(center=(80.0, 60.0), radius=4.0, score=confidence, bbox=(76, 56, 8, 8))
    return FlowerObservation(position=np.asarray(position, float), normal=n, normal_horizontal=flat,
                             disc_radius=0.04, confidence=confidence, range=distance, depth=distance,
                             normal_valid=True, detection=det)


def test_tracker_converges_and_rejects_outliers():
    rng = np.random.default_rng(0)
    target = np.array([1.0, -0.5, 1.3])
    tracker = TargetTracker()
    for k in range(100):
        t = 0.02 * k
        observations = [_observation(target + rng.normal(0.0, 0.01, 3),
                                     normal=(1.0, 0.1 * rng.normal(), 0.1 * rng.normal()))]
        if k % 10 == 5:  # a bad depth reading: 0.15 m behind, inside the association gate
            observations = [_observation(target + np.array([0.15, 0.0, 0.0]))]
        tracker.update(observations, t)
    best = tracker.best()
    assert best is not None and len(tracker.tracks) == 1
    assert np.linalg.norm(best.position - target) < 0.005
    assert best.normal @ np.array([1.0, 0.0, 0.0]) > math.cos(math.radians(3))
    assert tracker.rejected == 10
    assert best.confidence > 0.5
    # Far outliers start a tentative track that never takes over and is dropped.
    tracker.update([_observation(target + np.array([0.0, 2.0, 0.0]))], 2.0)
    assert tracker.best().track_id == best.track_id
    tracker.update([_observation(target + rng.normal(0.0, 0.01, 3))], 2.6)
    assert len(tracker.tracks) == 1
    # Unseen, it is remembered with a growing time_since_seen and a fading confidence.
    tracker.update([], 4.6)
    assert tracker.time_since_seen() == pytest.approx(2.0)
    assert tracker.best().confidence < best.confidence
    tracker.reset()
    assert tracker.tracks == [] and tracker.best() is None and tracker.time_since_seen() == math.inf


def test_tracker_keeps_two_flowers_apart():
    rng = np.random.default_rng(1)
    a, b = np.array([0.5, 0.5, 1.2]), np.array([-0.8, 0.9, 1.5])
    tracker = TargetTracker()
    for k in range(30):
        seen = [_observation(a + rng.normal(0, 0.01, 3), distance=0.8),
                _observation(b + rng.normal(0, 0.02, 3), normal=(0.0, -1.0, 0.0), distance=2.0)]
        tracker.update(seen[:: 1 if k % 2 else -1], 0.02 * k)
    tracks = tracker.tracks
    assert len(tracks) == 2
    by_x = sorted(tracks, key=lambda tr: -tr.position[0])
    assert np.linalg.norm(by_x[0].position - a) < 0.01 and np.linalg.norm(by_x[1].position - b) < 0.02
    assert by_x[1].normal @ np.array([0.0, -1.0, 0.0]) > 0.99
    assert tracker.best().track_id == by_x[0].track_id  # nearer, so more precise and more confident
    nearest = TargetTracker(selection="nearest")
    for k in range(5):
        nearest.update([_observation(a), _observation(b)], 0.02 * k)
    assert np.allclose(nearest.best(reference=b + 0.1).position, b)
    with pytest.raises(ConfigError, match="reference"):
        nearest.best()


def test_tracker_settings_are_validated():
    with pytest.raises(ConfigError, match="selection"):
        TrackerSettings(selection="random")
    with pytest.raises(ConfigError, match="association_distance"):
        TrackerSettings(association_distance=-1.0)
    with pytest.raises(ConfigError, match="min_hits"):
        TrackerSettings(min_hits=0)


# ------------------------------------------------------------------ pipeline
def test_perception_pipeline_tracks_the_flower(rig):
    perception = Perception(detector="classical", image_size=(_W, _H))
    assert perception.update(rig.view_flower(6, 1.0, 0.3, 0.0, (0.0, 0.0))[0], 0.0) is None  # tentative
    target = None
    for k, distance in enumerate((1.0, 0.9, 0.8, 0.7, 0.6)):
        obs, p, n = rig.view_flower(6, distance, 0.3, 0.05 * k, (0.1 * k, -0.05 * k))
        target = perception.update(obs, 0.02 * (k + 1))
    assert target is not None
    assert np.linalg.norm(perception.target_estimate - p) < 0.01
    assert perception.normal_estimate @ n > math.cos(math.radians(3))
    assert 0.0 < perception.confidence <= 1.0 and perception.time_since_seen == 0.0
    # Looking away, the locked target is kept and ages.
    obs = rig.look(p + np.array([0.0, 0.0, 0.3]), p + np.array([0.0, 0.0, 3.0]))
    assert perception.update(obs, 1.0).track_id == target.track_id
    assert perception.time_since_seen == pytest.approx(1.0 - 0.1)
    with pytest.raises(ConfigError, match="image_size"):
        Perception(image_size=(320, 240)).update(obs, 0.0)
    perception.reset()
    assert perception.target_estimate is None and perception.confidence == 0.0
