"""Perception-driven targeting: find sunflowers in the arm camera's RGB-D images.

Pipeline (:class:`Perception`): :mod:`~skygrip_agents.perception.detection` (a
:class:`Detector` finds seed discs in the RGB image; :class:`ClassicalDetector`
uses OpenCV colour segmentation and a petal-ring test) ->
:mod:`~skygrip_agents.perception.localization` (robust disc depth, deprojection through
the arm's forward kinematics to the world, facing normal from a plane fit) ->
:mod:`~skygrip_agents.perception.fusion` (a :class:`TargetTracker` of per-flower Kalman
filters with outlier gating).

World frame z up, SI units; image pixels ``(u, v)`` from the top-left. The learned
detector (:mod:`~skygrip_agents.perception.learned`, torch) loads on first use: its names
here (``LearnedDetector``, ``CenterNet``, ...) are imported when first asked for.

Example::

    perception = Perception(detector="classical", image_size=(160, 120))
    target = perception.update(obs, t)          # obs from obs_mode="rgbd"
    if target is not None:
        goal = target.position + 0.04 * target.normal
"""

from __future__ import annotations

import importlib

from skygrip_agents.perception.classical import ClassicalDetector, ClassicalDetectorSettings
from skygrip_agents.perception.detection import (
    DETECTOR_KINDS,
    Detection,
    Detector,
    DetectorUnavailableError,
    make_detector,
)
from skygrip_agents.perception.fusion import TargetTracker, TrackedFlower, TrackerSettings
from skygrip_agents.perception.localization import (
    FlowerObservation,
    LocalizerSettings,
    camera_pose_in_world,
    deproject,
    localize,
    project,
    robust_depth,
)
from skygrip_agents.perception.pipeline import Perception

# Loaded on first use (torch): the classical pipeline never pays for it.
_LAZY = {name: "skygrip_agents.perception.learned" for name in (
    "CenterNet", "INPUT_SIZE", "LearnedDetector", "NUM_OUTPUTS", "PACKAGED_WEIGHTS", "STRIDE", "decode",
    "fold_batch_norm")}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'skygrip_agents.perception' has no attribute {name!r}")


__all__ = [
    *_LAZY,
    "DETECTOR_KINDS",
    "ClassicalDetector",
    "ClassicalDetectorSettings",
    "Detection",
    "Detector",
    "DetectorUnavailableError",
    "FlowerObservation",
    "LocalizerSettings",
    "Perception",
    "TargetTracker",
    "TrackedFlower",
    "TrackerSettings",
    "camera_pose_in_world",
    "deproject",
    "localize",
    "make_detector",
    "project",
    "robust_depth",
]
