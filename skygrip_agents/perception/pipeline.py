"""The perception pipeline: detect seed discs, localize them with depth, fuse them over time."""

from __future__ import annotations

import numpy as np

from skygrip_agents.perception.detection import Detector, make_detector
from skygrip_agents.perception.fusion import TargetTracker, TrackedFlower, TrackerSettings
from skygrip_agents.perception.localization import FlowerObservation, LocalizerSettings, localize
from skygrip_env import ConfigError, check_int, state_layout
from skygrip_env import robot_spec as spec

_UAV_POS = state_layout("rgbd").uav_pos


class Perception:
    """Camera-only flower targeting for ``obs_mode="rgbd"`` observations.

    Each :meth:`update` detects seed discs in ``obs["rgb"]``, localizes them
    with ``obs["depth"]`` and the UAV pose and arm angles in ``obs["state"]``
    (:func:`~skygrip_agents.perception.localization.localize`) and fuses them into
    flower tracks (:class:`~skygrip_agents.perception.fusion.TargetTracker`). The
    target is the best confirmed track; once chosen it stays locked (while it
    is tracked, even out of view) until :meth:`reset`, so the vehicle does not
    switch flowers mid-approach.

    Everything is in the world frame, SI units: positions in m, times in s
    (the caller's clock, e.g. the env's simulated time).

    Args:
        detector: ``"classical"``, ``"learned"`` or a :class:`Detector` instance.
        image_size: ``(width, height)`` of the rgbd images, px; None = read from each frame.
        fovy: vertical field of view of the camera, deg.
        tracker: fusion settings.
        localizer: depth-association settings.
        lock_target: keep the first selected track as the target.
    """

    def __init__(
        self,
        detector: str | Detector = "classical",
        image_size: tuple[int, int] | None = (160, 120),
        fovy: float = spec.CAMERA_FOVY,
        tracker: TrackerSettings | None = None,
        localizer: LocalizerSettings | None = None,
        lock_target: bool = True,
    ) -> None:
        self.detector = make_detector(detector) if isinstance(detector, str) else detector
        if not isinstance(self.detector, Detector):
            raise ConfigError(f"detector={detector!r} is not allowed; give a kind name or a Detector")
        self.image_size = None if image_size is None else _check_size(image_size)
        self.fovy = float(fovy)
        self.tracker = TargetTracker(tracker)
        self.localizer = localizer or LocalizerSettings()
        self.lock_target = bool(lock_target)
        self._K = None if self.image_size is None else spec.camera_intrinsics(*self.image_size, self.fovy)
        self.reset()

    def reset(self) -> None:
        """Forget every track and the locked target (call at each episode start)."""
        self.tracker.reset()
        self._locked: int | None = None
        self.target: TrackedFlower | None = None
        self.observations: list[FlowerObservation] = []

    def update(self, obs: dict, t: float) -> TrackedFlower | None:
        """Process one rgbd observation taken at time ``t`` (s); returns the target track or None.

        ``obs`` holds ``state`` (26,), ``rgb`` (H, W, 3) uint8 and ``depth``
        (H, W, 1) float32 m. The returned :class:`TrackedFlower` has
        ``position`` (the pollination point), ``normal``, ``confidence`` and
        ``time_since_seen``; the flight target is ``position + standoff * normal``.
        """
        rgb, depth, state = obs["rgb"], obs["depth"], obs["state"]
        K = self._intrinsics(rgb.shape)
        observations = []
        for detection in self.detector.detect(rgb):
            seen = localize(detection, depth, state, K, self.localizer)
            if seen is not None:
                observations.append(seen)
        self.observations = observations
        self.tracker.update(observations, t)
        self.target = self._select(np.asarray(state[_UAV_POS], dtype=float))
        return self.target

    def _intrinsics(self, shape: tuple[int, ...]) -> np.ndarray:
        height, width = shape[:2]
        if self.image_size is None:
            return spec.camera_intrinsics(width, height, self.fovy)
        if (width, height) != self.image_size:
            raise ConfigError(
                f"image_size={self.image_size} does not match the observation's {width}x{height} images; "
                f"pass image_size=({width}, {height}) or None")
        return self._K

    def _select(self, uav_pos: np.ndarray) -> TrackedFlower | None:
        if self.lock_target and self._locked is not None:
            locked = self.tracker.get(self._locked)
            if locked is not None:
                return locked
        best = self.tracker.best(reference=uav_pos)
        self._locked = None if best is None else best.track_id
        return best

    @property
    def target_estimate(self) -> np.ndarray | None:
        """Pollination point of the target (world, m), or None."""
        return None if self.target is None else self.target.position.copy()

    @property
    def normal_estimate(self) -> np.ndarray | None:
        """Facing normal of the target (world, unit), or None."""
        return None if self.target is None else self.target.normal.copy()

    @property
    def confidence(self) -> float:
        """Confidence of the target in [0, 1] (0 without one)."""
        return 0.0 if self.target is None else self.target.confidence

    @property
    def time_since_seen(self) -> float:
        """Seconds since the target was last seen (inf without one)."""
        return float("inf") if self.target is None else self.target.time_since_seen


def _check_size(size) -> tuple[int, int]:
    if not (isinstance(size, (tuple, list)) and len(size) == 2):
        raise ConfigError(f"image_size={size!r} is not allowed; give (width, height) integers in [16, 4096]")
    return check_int("image_size[0] (width)", size[0], 16, 4096), \
        check_int("image_size[1] (height)", size[1], 16, 4096)
