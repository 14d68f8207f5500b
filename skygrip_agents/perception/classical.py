"""Classical sunflower detector: HSV colour segmentation and a petal-ring test (OpenCV).

A sunflower head seen by the arm camera is a dark-brown seed disc inside a ring
of yellow petals (disc radius = 0.42 x head radius, so the petals span about
0.95-2.4 disc radii from the centre). The detector

1. segments dark-brown ("disc") and yellow ("petal") pixels in HSV;
2. takes each connected dark region as a candidate disc and fits an ellipse to
   it from its second moments (a circle seen at an angle is an ellipse; its
   semi-major axis is the disc radius in px);
3. samples two elliptical rings at ``ring_scales`` x the disc axes and keeps the
   candidate only if petals cover at least ``min_ring_coverage`` of the ring's
   directions (among those inside the image).

The ring test is what rejects the room's colour distractors: yellow rack tags
and leaves have no dark disc inside, and brown pots or dark clutter have no
petals around them. The score is the ring coverage times how well the region
fills its ellipse.

Hue is OpenCV's 0-180 scale; saturation and value are 0-255.
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from skygrip_agents.common.settings import Check, Settings, integer, integer_pair, real, setting
from skygrip_agents.common.validation import above, check_real
from skygrip_agents.perception.detection import Detection, Detector
from skygrip_env import ConfigError


def _check_ring_scales(name: str, scales) -> None:
    if not isinstance(scales, tuple) or not scales:
        raise ConfigError(f"{name}={scales!r} is not allowed; give a non-empty tuple of disc radii")
    for i, scale in enumerate(scales):
        check_real(f"{name}[{i}]", scale, above(1.0), 2.4)


_BYTE = integer(0, 255)
_FRACTION = real(0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class ClassicalDetectorSettings(Settings):
    """Thresholds of :class:`ClassicalDetector` (colours measured on the SkyGrip renders)."""

    petal_hue: tuple[int, int] = setting((17, 40), integer_pair(0, 180), "hue of petal pixels, OpenCV 0-180")
    petal_min_saturation: int = setting(100, _BYTE, "lower bound of petal pixels' saturation")
    petal_min_value: int = setting(95, _BYTE, "lower bound of petal pixels' value")
    disc_hue: tuple[int, int] = setting((3, 19), integer_pair(0, 180), "hue of seed-disc pixels, 0-180")
    disc_min_saturation: int = setting(110, _BYTE, "lower bound of disc pixels' saturation")
    disc_value: tuple[int, int] = setting((15, 150), integer_pair(0, 255), "value (brightness) of disc pixels")
    min_disc_area: int = setting(2, integer(1, 10**6), "px, the smallest candidate disc")
    max_disc_area_fraction: float = setting(0.5, real(1e-4, 1.0), "the largest candidate disc, share of the image")
    min_axis_ratio: float = setting(0.15, _FRACTION, "smallest minor/major axis ratio (rejects slivers, "
                                                     "edge-on views)")
    ring_scales: tuple[float, ...] = setting((1.35, 1.75), Check("a tuple of numbers in (1, 2.4]",
                                                                 _check_ring_scales),
                                             "radii of the petal rings, disc radii (petals span ~0.95-2.4)")
    ring_margin: float = setting(0.75, real(0.0, 5.0), "px added to each ring radius (off the disc's own edge)")
    ring_samples: int = setting(32, integer(8, 360), "directions sampled on each ring")
    min_ring_coverage: float = setting(0.65, _FRACTION, "share of in-image directions that must see petals")
    min_ring_in_image: float = setting(0.4, _FRACTION, "share of ring directions that must fall in the image")
    min_score: float = setting(0.5, _FRACTION, "detections below this score are dropped")


class ClassicalDetector(Detector):
    """Seed-disc detector from colour segmentation and a petal-ring test.

    Args:
        settings: thresholds (:class:`ClassicalDetectorSettings`); keyword
            overrides may be given instead, e.g. ``ClassicalDetector(min_score=0.6)``.
    """

    def __init__(self, settings: ClassicalDetectorSettings | None = None, **overrides) -> None:
        base = settings or ClassicalDetectorSettings()
        self.settings = dataclasses.replace(base, **overrides) if overrides else base
        s = self.settings
        self._petal_lo = np.array([s.petal_hue[0], s.petal_min_saturation, s.petal_min_value], np.uint8)
        self._petal_hi = np.array([s.petal_hue[1], 255, 255], np.uint8)
        self._disc_lo = np.array([s.disc_hue[0], s.disc_min_saturation, s.disc_value[0]], np.uint8)
        self._disc_hi = np.array([s.disc_hue[1], 255, s.disc_value[1]], np.uint8)
        angles = 2 * np.pi * np.arange(s.ring_samples) / s.ring_samples
        self._ring_cos, self._ring_sin = np.cos(angles), np.sin(angles)
        self._ring_scales = np.asarray(s.ring_scales, dtype=float)[:, None]
        self._kernel = np.ones((3, 3), np.uint8)

    def masks(self, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(petal, disc) uint8 masks (255 = in class) of an RGB image; for debugging and tuning."""
        hsv = cv2.cvtColor(_check_image(rgb), cv2.COLOR_RGB2HSV)
        petal = cv2.inRange(hsv, self._petal_lo, self._petal_hi)
        return petal, cv2.inRange(hsv, self._disc_lo, self._disc_hi)

    def detect(self, rgb: np.ndarray) -> list[Detection]:
        """Seed discs in ``rgb`` (uint8 H x W x 3), best score first."""
        petal, disc = self.masks(rgb)
        height, width = disc.shape
        count, labels, stats, _ = cv2.connectedComponentsWithStats(disc, connectivity=8)
        areas = stats[1:, cv2.CC_STAT_AREA]
        max_area = self.settings.max_disc_area_fraction * height * width
        keep = np.flatnonzero((areas >= self.settings.min_disc_area) & (areas <= max_area)) + 1
        if keep.size == 0:
            return []
        petal = cv2.dilate(petal, self._kernel)  # tolerate anti-aliased petal edges
        found = []
        for k in keep:
            detection = self._candidate(labels, int(k), stats[k], petal)
            if detection is not None:
                found.append(detection)
        return _suppress_duplicates(sorted(found, key=lambda d: -d.score))

    def _candidate(self, labels: np.ndarray, k: int, stat: np.ndarray, petal: np.ndarray) -> Detection | None:
        s = self.settings
        x, y, w, h = (int(stat[i]) for i in range(4))
        rows, cols = np.nonzero(labels[y:y + h, x:x + w] == k)
        cu, cv = cols.mean(), rows.mean()
        du, dv = cols - cu, rows - cv
        # Second moments of a filled ellipse: variance a^2/4 along each axis; +1/12 per px of width.
        suu, svv, suv = (du * du).mean() + 1 / 12, (dv * dv).mean() + 1 / 12, (du * dv).mean()
        spread = math.sqrt(0.25 * (suu - svv) ** 2 + suv * suv)
        major = 2.0 * math.sqrt(0.5 * (suu + svv) + spread)
        minor = 2.0 * math.sqrt(max(0.5 * (suu + svv) - spread, 1e-6))
        if minor < s.min_axis_ratio * major:
            return None
        angle = 0.5 * math.atan2(2 * suv, suu - svv)
        coverage, inside = self._ring_coverage(petal, x + cu, y + cv, major, minor, angle)
        if inside < s.min_ring_in_image or coverage < s.min_ring_coverage:
            return None
        fill = rows.size / (math.pi * major * minor)
        score = coverage * min(1.0, fill / 0.7)
        if score < s.min_score:
            return None
        return Detection(center=(x + cu + 0.5, y + cv + 0.5), radius=major, score=float(score),
                         bbox=(x, y, w, h), minor_radius=minor, angle=angle)

    def _ring_coverage(self, petal: np.ndarray, cu: float, cv: float, major: float, minor: float,
                       angle: float) -> tuple[float, float]:
        """(fraction of in-image ring directions on petals, fraction of directions in the image)."""
        m = self.settings.ring_margin
        a = self._ring_scales * major + m  # (scales, 1)
        b = self._ring_scales * minor + m
        ex, ey = a * self._ring_cos, b * self._ring_sin  # (scales, samples), ellipse frame
        ca, sa = math.cos(angle), math.sin(angle)
        uu = np.floor(cu + ca * ex - sa * ey).astype(np.intp)
        vv = np.floor(cv + sa * ex + ca * ey).astype(np.intp)
        height, width = petal.shape
        valid = (uu >= 0) & (uu < width) & (vv >= 0) & (vv < height)
        hit = np.zeros(valid.shape, dtype=bool)
        hit[valid] = petal[vv[valid], uu[valid]] > 0
        direction_valid = valid.any(axis=0)
        n_valid = int(direction_valid.sum())
        if n_valid == 0:
            return 0.0, 0.0
        return float(hit.any(axis=0).sum()) / n_valid, n_valid / valid.shape[1]


def _suppress_duplicates(detections: list[Detection]) -> list[Detection]:
    """Drop detections centred inside a better one's disc (a disc split by its texture)."""
    kept: list[Detection] = []
    for det in detections:
        if all(math.hypot(det.u - k.u, det.v - k.v) > k.radius for k in kept):
            kept.append(det)
    return kept


def _check_image(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ConfigError(f"rgb has shape {rgb.shape} and dtype {rgb.dtype}; expected uint8 (H, W, 3)")
    return np.ascontiguousarray(rgb)
