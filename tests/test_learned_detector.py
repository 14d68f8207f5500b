"""The learned (CenterNet-style) detector: packaged weights, rendered frames, API and settings."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
import torch  # a test dependency (make test installs it): missing torch must fail, not skip

import skygrip_env  # noqa: E402,F401  (registers the SkyGrip-* ids)
from skygrip_agents.perception import (  # noqa: E402
    INPUT_SIZE,
    NUM_OUTPUTS,
    PACKAGED_WEIGHTS,
    STRIDE,
    CenterNet,
    DetectorUnavailableError,
    LearnedDetector,
    Perception,
    fold_batch_norm,
    localize,
    make_detector,
    project,
)
from skygrip_env import (
    CameraRig,  # noqa: E402
    ConfigError,  # noqa: E402
)
from skygrip_env import robot_spec as spec  # noqa: E402

_W, _H = 160, 120
_K = spec.camera_intrinsics(_W, _H)


@pytest.fixture(scope="module")
def rig():
    r = CameraRig(num_flowers=2)
    yield r
    r.env.close()


@pytest.fixture(scope="module")
def detector():
    torch.set_num_threads(1)
    return LearnedDetector()


def test_packaged_weights_load_and_are_small(detector):
    assert PACKAGED_WEIGHTS.is_file()
    assert PACKAGED_WEIGHTS.stat().st_size < 2 * 1024 * 1024
    state = torch.load(PACKAGED_WEIGHTS, weights_only=True)
    assert all(v.dtype == torch.float16 for v in state.values())
    assert not detector.network.training
    assert all(torch.isfinite(p).all() for p in detector.network.parameters())


# ------------------------------------------------------------------ rendered frames
@pytest.mark.parametrize("seed, distance, azimuth, roll, q, off", [
    (0, 0.35, 0.0, 0.0, (0.0, 0.0), (0.0, 0.0)),
    (1, 0.6, 0.5, 0.2, (0.3, -0.2), (0.15, -0.1)),
    (2, 1.2, -0.7, -0.25, (-0.5, 0.4), (-0.2, 0.1)),
    (3, 2.5, 0.3, 0.1, (0.6, 0.2), (0.1, 0.15)),
])
def test_finds_the_flower_at_its_pollination_point(rig, detector, seed, distance, azimuth, roll, q, off):
    obs, p, _ = rig.view_flower(seed, distance, azimuth, roll, q, off)
    u, v, depth = project(p, obs["state"], _K)
    assert 0 < u < _W and 0 < v < _H and depth > 0
    detections = detector.detect(obs["rgb"])
    near = [d for d in detections if math.hypot(d.u - u, d.v - v) <= 3.0]
    assert len(near) == 1, (detections, (u, v))
    det = near[0]
    assert detector.score_threshold <= det.score <= 1.0
    x, y, w, h = det.bbox
    assert x <= det.u <= x + w and y <= det.v <= y + h
    radius = rig.raw.model.geom_size[rig.raw.model.geom("flower0_disc").id, 0]
    assert det.radius == pytest.approx(radius * _K[1, 1] / depth, rel=0.35, abs=1.0)
    assert 0.0 < det.minor_radius <= det.radius


def test_localizes_the_flower_through_the_pipeline(rig, detector):
    obs, p, n = rig.view_flower(1, 0.6, 0.5, 0.2, (0.3, -0.2), (0.15, -0.1))
    det = max(detector.detect(obs["rgb"]), key=lambda d: d.score)
    seen = localize(det, obs["depth"], obs["state"], _K)
    assert seen is not None
    assert np.linalg.norm(seen.position - p) < 0.02
    assert seen.normal_horizontal @ n > math.cos(math.radians(15))
    # Through Perception: a track is confirmed on its second hit (TrackerSettings.min_hits = 2),
    # so two frames from nearby viewpoints must give a target at the pollination point.
    perception = Perception(detector=detector)
    assert perception.update(obs, 0.0) is None and len(perception.observations) == 1  # tentative
    obs2, p2, _ = rig.view_flower(1, 0.55, 0.45, 0.15, (0.25, -0.15), (0.1, -0.05))
    np.testing.assert_array_equal(p2, p)  # the same seed: the same flower
    target = perception.update(obs2, 0.02)
    assert len(perception.observations) == 1
    assert target is not None, "two detections of one flower must confirm a target"
    assert target.hits == 2 and target.time_since_seen == 0.0
    assert np.linalg.norm(target.position - p) < 0.02
    assert target.normal @ n > math.cos(math.radians(15))
    assert np.linalg.norm(perception.target_estimate - p) < 0.02


def test_nothing_on_walls_and_yellow_distractors(rig, detector):
    rig.env.reset(seed=5)
    m, d = rig.raw.model, rig.raw.data
    frames = 0
    for g in range(m.ngeom):
        name = m.geom(g).name or ""
        if "tag" not in name and "leaf" not in name:
            continue
        target = d.geom_xpos[g].copy()
        for distance in (0.3, 0.8):
            cam = target + np.array([0.0, -np.sign(target[1]) * distance, 0.05])
            assert detector.detect(rig.look(cam, target, roll=0.1)["rgb"]) == [], (name, distance)
            frames += 1
    assert frames >= 8
    for cam, target in (((2.5, 0.3, 1.5), (3.0, 0.3, 1.4)), ((-2.5, -0.5, 1.2), (-3.0, -0.9, 1.0))):
        assert detector.detect(rig.look(np.array(cam), np.array(target))["rgb"]) == []


# ------------------------------------------------------------------ API
def test_output_shapes_and_determinism(rig, detector):
    obs, _, _ = rig.view_flower(0, 0.6, 0.2, 0.0, (0.0, 0.0))
    rgb = obs["rgb"].copy()
    maps = detector.predict(rgb)
    assert maps.shape == (NUM_OUTPUTS, INPUT_SIZE[1] // STRIDE, INPUT_SIZE[0] // STRIDE)
    assert maps.dtype == np.float32
    np.testing.assert_array_equal(maps, detector.predict(rgb))
    np.testing.assert_array_equal(rgb, obs["rgb"])  # the input is not modified
    first = detector.detect(rgb)
    assert first == detector.detect(rgb)
    assert first == LearnedDetector().detect(rgb)
    assert [d.score for d in first] == sorted((d.score for d in first), reverse=True)
    # Other image sizes are resized to 160 x 120 and the detections scaled back.
    big = np.repeat(np.repeat(rgb, 2, axis=0), 2, axis=1)
    scaled = detector.detect(big)
    assert len(scaled) == len(first)
    for a, b in zip(first, scaled, strict=True):
        assert math.hypot(2 * a.u - b.u, 2 * a.v - b.v) <= 3.0
        assert b.radius == pytest.approx(2 * a.radius, rel=0.2)
    assert detector.detect(np.zeros((_H, _W, 3), np.uint8)) == []


def test_network_shapes_and_batch_norm_folding():
    torch.manual_seed(0)
    net = CenterNet(batch_norm=True)
    x = torch.rand(2, 3, INPUT_SIZE[1], INPUT_SIZE[0]) * 255
    net.train()
    net(x)  # updates the running statistics
    net.eval()
    with torch.no_grad():
        expected = net(x)
        folded = fold_batch_norm(net)
        assert folded(x).shape == (2, NUM_OUTPUTS, INPUT_SIZE[1] // STRIDE, INPUT_SIZE[0] // STRIDE)
        torch.testing.assert_close(folded(x), expected, rtol=1e-4, atol=1e-4)


def test_factory_builds_the_learned_detector():
    det = make_detector("learned", score_threshold=0.6)
    assert isinstance(det, LearnedDetector)
    assert det.score_threshold == 0.6
    with pytest.raises(DetectorUnavailableError, match="weights"):
        make_detector("learned", weights="/nonexistent/center_net.pt")


@pytest.mark.parametrize("kwargs, name", [
    (dict(score_threshold=1.5), "score_threshold"),
    (dict(score_threshold=0.0), "score_threshold"),
    (dict(max_detections=0), "max_detections"),
    (dict(max_detections=2.5), "max_detections"),
    (dict(device="no-such-device"), "device"),
])
def test_settings_are_validated(kwargs, name):
    with pytest.raises(ConfigError, match=name):
        LearnedDetector(**kwargs)


def test_missing_or_wrong_weights_fail_clearly(tmp_path, detector):
    with pytest.raises(DetectorUnavailableError, match="not found"):
        LearnedDetector(weights=tmp_path / "missing.pt")
    wrong = tmp_path / "wrong.pt"
    torch.save({"conv.weight": torch.zeros(1)}, wrong)
    with pytest.raises(DetectorUnavailableError, match="do not fit"):
        LearnedDetector(weights=wrong)
    with pytest.raises(ConfigError, match="uint8"):
        detector.detect(np.zeros((_H, _W), np.float32))
