"""What a task draws at reset: flower poses and the vehicle's start, as plain data."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class FlowerPose:
    """A sunflower's randomized figures: disc centre (world, m), facing yaw (rad), head radius (m),
    and the height (m) of its base body: 0 on the floor (a pedestal and pot); on a bench, the
    tier's top minus the pedestal's height, so the pot stands on the tier."""

    disc_center: np.ndarray
    yaw: float
    head_radius: float
    base_z: float = 0.0

    @property
    def normal(self) -> np.ndarray:
        return np.array([math.cos(self.yaw), math.sin(self.yaw), 0.0])


@dataclass(frozen=True)
class EpisodeStart:
    """What a task draws at reset."""

    flowers: tuple[FlowerPose, ...]
    target_pos: np.ndarray  # world, m
    target_normal: np.ndarray  # world, unit
    uav_pos: np.ndarray
    uav_quat: np.ndarray  # wxyz
    uav_vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    uav_rate: np.ndarray = field(default_factory=lambda: np.zeros(3))
    arm_q: np.ndarray = field(default_factory=lambda: np.zeros(2))
