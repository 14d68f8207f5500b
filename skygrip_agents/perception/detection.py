"""What a flower detector returns, the interface every detector implements, and a factory.

Image coordinates: ``(u, v)`` in pixels from the top-left corner of the image,
u to the right, v down; pixel ``(col, row)`` covers ``[col, col + 1) x [row, row + 1)``,
so its centre is at ``(col + 0.5, row + 0.5)`` (the convention of
:func:`skygrip_env.robot_spec.camera_intrinsics`, principal point at ``(W/2, H/2)``).
"""

from __future__ import annotations

import abc
import dataclasses
import importlib
from typing import Any

import numpy as np

from skygrip_env import ConfigError, check_choice

#: Detector kinds ``make_detector`` knows: kind -> "module:Class".
DETECTOR_KINDS = {
    "classical": "skygrip_agents.perception.classical:ClassicalDetector",
    "learned": "skygrip_agents.perception.learned:LearnedDetector",
}


class DetectorUnavailableError(ConfigError):
    """A known detector kind cannot be built here (module, weights or dependency missing)."""


@dataclasses.dataclass(frozen=True)
class Detection:
    """One sunflower seed disc seen in an image.

    Attributes:
        center: ``(u, v)`` of the disc centre, px (sub-pixel, see the module docstring).
        radius: the disc's semi-major axis, px (the disc radius: a circle seen at an
            angle only shrinks along its minor axis).
        score: detection confidence in [0, 1].
        bbox: ``(x, y, w, h)`` of the disc, integer px.
        minor_radius: the semi-minor axis, px (``radius`` if the detector fits circles).
        angle: direction of the major axis, rad from +u towards +v.
    """

    center: tuple[float, float]
    radius: float
    score: float
    bbox: tuple[int, int, int, int]
    minor_radius: float | None = None
    angle: float = 0.0

    @property
    def u(self) -> float:
        return self.center[0]

    @property
    def v(self) -> float:
        return self.center[1]

    @property
    def axes(self) -> tuple[float, float]:
        """(semi-major, semi-minor) axes, px."""
        return self.radius, self.radius if self.minor_radius is None else self.minor_radius


class Detector(abc.ABC):
    """Finds sunflower seed discs in RGB images."""

    @abc.abstractmethod
    def detect(self, rgb: np.ndarray) -> list[Detection]:
        """Detections in ``rgb`` (uint8, H x W x 3, RGB order), best score first."""


def make_detector(kind: str = "classical", **settings: Any) -> Detector:
    """Build a detector by name: ``"classical"`` (OpenCV) or ``"learned"``.

    ``settings`` go to the detector's constructor. Raises
    :class:`~skygrip_env.ConfigError` for an unknown kind and
    :class:`DetectorUnavailableError` when the kind's module (or its weights,
    as the module reports) is missing.
    """
    check_choice("detector", kind, DETECTOR_KINDS)
    module_name, class_name = DETECTOR_KINDS[kind].split(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and module_name.startswith(exc.name):
            raise DetectorUnavailableError(
                f"detector={kind!r} is not available: module {module_name} is not installed "
                f"(allowed and available: 'classical')") from exc
        raise DetectorUnavailableError(
            f"detector={kind!r} is not available: its dependency {exc.name!r} is missing") from exc
    try:
        return getattr(module, class_name)(**settings)
    except (FileNotFoundError, OSError) as exc:
        raise DetectorUnavailableError(f"detector={kind!r} is not available: {exc}") from exc
