"""The rgbd mission's patrol of the farm: each bench side swept from the aisle facing it."""

from __future__ import annotations

import math

import numpy as np

from skygrip_env import farm_layout as farm

__all__ = ["patrol_legs"]


def patrol_legs(altitude: float) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The patrol's legs: (start, end (world, m), heading (rad) to face), at ``altitude`` (m).

    Sweeps run from one end of the benches to the other, standing off the far side of
    the aisle so that the camera's +-29 deg vertical view spans both tiers; the order
    keeps the moves between legs short (from the home pad at the west end).
    """
    x0, x1 = -farm.BENCH_HALF_LENGTH - 0.3, farm.BENCH_HALF_LENGTH + 0.3
    legs = [
        (0.45, -math.pi / 2, x0, x1),   # central aisle, facing bench 0's inner side (-y)
        (-0.45, math.pi / 2, x1, x0),   # central aisle, facing bench 1's inner side (+y)
        (-2.25, math.pi / 2, x0, x1),   # south outer aisle, facing bench 0's outer side (+y)
        (2.25, -math.pi / 2, x1, x0),   # north outer aisle, facing bench 1's outer side (-y)
    ]
    return [(np.array([a, y, altitude]), np.array([b, y, altitude]), yaw) for y, yaw, a, b in legs]
