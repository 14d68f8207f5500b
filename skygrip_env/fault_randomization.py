"""Fault randomization: a fault set drawn per episode from the env's own RNG (``randomize_faults``).

Off by default (``randomize_faults=False``: nothing is drawn, the episodes are the ones
without this module). ``True`` draws from :data:`DEFAULT_DISTRIBUTION`; a mapping changes
it: ``{"probability": 0.3, "wind_speed": (0, 2)}`` keeps the other rows. Each fault group
below is on in an episode with ``probability``, independently of the others; a group that
is on draws its values uniformly from its ranges, one that is off leaves the env's own
argument (e.g. ``wind_speed=0.5``) in force.

======================  ==============================  =====================================
group                   keys (uniform ranges)           default ranges
======================  ==============================  =====================================
``wind``                ``wind_speed``, ``gust_std``    0-3 m/s, 0-1.5 m/s
``latency``             ``action_latency``              0-0.06 s (rounded to the agent period)
``mass``                ``mass_scale``                  0.8-1.3
``rotor``               ``rotor_efficiency``,           one rotor (drawn) at 0.6-1 of its
                        ``rotor_fault_time``            thrust from 0-3 s
``depth_dropout``       ``depth_missing_prob``          0-0.3
``blackout``            ``camera_blackout``             0-1.5 s
``mount``               ``camera_translation``,         0-0.015 m, 0-1.5 deg (the std of
                        ``camera_rotation``             ``camera_pose_error``)
``image_noise``         ``image_noise_std``             0-10
======================  ==============================  =====================================

The camera groups act in ``obs_mode="rgbd"`` only (they are drawn in every mode, so an
episode's other draws do not depend on the observation mode). The draws come after the
episode's start and flowers are drawn, so seed ``s`` places the flowers where it does
without randomization. The reset's ``info["faults"]`` names the groups that are on, with
the values they set (e.g. ``{"wind_speed": 2.1, "gust_std": 0.7}``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from skygrip_env.errors import ConfigError, check_range

__all__ = ["DEFAULT_DISTRIBUTION", "FAULT_GROUPS", "FaultDistribution", "check_randomize_faults"]

#: group -> its keys, in draw order.
FAULT_GROUPS: dict[str, tuple[str, ...]] = {
    "wind": ("wind_speed", "gust_std"),
    "latency": ("action_latency",),
    "mass": ("mass_scale",),
    "rotor": ("rotor_efficiency", "rotor_fault_time"),
    "depth_dropout": ("depth_missing_prob",),
    "blackout": ("camera_blackout",),
    "mount": ("camera_translation", "camera_rotation"),
    "image_noise": ("image_noise_std",),
}

#: key -> (low, high) of the uniform draw; and the probability that each group is on.
DEFAULT_DISTRIBUTION: dict[str, Any] = {
    "probability": 0.5,
    "wind_speed": (0.0, 3.0), "gust_std": (0.0, 1.5),
    "action_latency": (0.0, 0.06),
    "mass_scale": (0.8, 1.3),
    "rotor_efficiency": (0.6, 1.0), "rotor_fault_time": (0.0, 3.0),
    "depth_missing_prob": (0.0, 0.3),
    "camera_blackout": (0.0, 1.5),
    "camera_translation": (0.0, 0.015), "camera_rotation": (0.0, 1.5),
    "image_noise_std": (0.0, 10.0),
}

#: key -> the bounds the env's own argument allows (config.PARAMETERS).
_BOUNDS: dict[str, tuple[float, float]] = {
    "wind_speed": (0.0, 5.0), "gust_std": (0.0, 3.0), "action_latency": (0.0, 0.2), "mass_scale": (0.5, 2.0),
    "rotor_efficiency": (0.3, 1.0), "rotor_fault_time": (0.0, 60.0), "depth_missing_prob": (0.0, 0.9),
    "camera_blackout": (0.0, 5.0), "camera_translation": (0.0, 0.05), "camera_rotation": (0.0, 5.0),
    "image_noise_std": (0.0, 30.0),
}


@dataclass(frozen=True)
class FaultDistribution:
    """The validated distribution (see the module docstring)."""

    probability: float
    ranges: tuple[tuple[str, float, float], ...]  # (key, low, high) in FAULT_GROUPS' order

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """One episode's faults: the values of the groups that are on, by key. Per group one
        uniform draw decides whether it is on, then one per key (and the rotor's index)."""
        bounds = {key: (low, high) for key, low, high in self.ranges}
        drawn: dict[str, Any] = {}
        for keys in FAULT_GROUPS.values():
            if rng.uniform() >= self.probability:
                continue
            for key in keys:
                low, high = bounds[key]
                value = float(rng.uniform(low, high))
                if key == "rotor_efficiency":
                    efficiency = [1.0, 1.0, 1.0, 1.0]
                    efficiency[int(rng.integers(4))] = value
                    drawn[key] = tuple(efficiency)
                else:
                    drawn[key] = value
        return drawn


def check_randomize_faults(name: str, value: Any) -> FaultDistribution | None:
    """``randomize_faults``: False / None (off), True (the default distribution) or a mapping of
    changes to it; returns the distribution (None when off) or raises ConfigError."""
    if value is None or value is False:
        return None
    if value is True:
        changes: Mapping[str, Any] = {}
    elif isinstance(value, Mapping):
        changes = value
    else:
        raise ConfigError(f"{name}={value!r} must be False, True or a mapping of changes to the default "
                          f"distribution (keys: {', '.join(DEFAULT_DISTRIBUTION)})")
    unknown = sorted(set(changes) - set(DEFAULT_DISTRIBUTION))
    if unknown:
        raise ConfigError(f"{name}: unknown key {unknown[0]!r}; choose from {', '.join(DEFAULT_DISTRIBUTION)}")
    merged = {**DEFAULT_DISTRIBUTION, **changes}
    probability = float(check_range(f"{name}['probability']", merged["probability"], 0.0, 1.0))
    ranges = []
    for keys in FAULT_GROUPS.values():
        for key in keys:
            pair = merged[key]
            try:
                low, high = (float(v) for v in pair)
            except (TypeError, ValueError):
                raise ConfigError(f"{name}[{key!r}]={pair!r} must be a (low, high) pair of numbers") from None
            lo, hi = _BOUNDS[key]
            check_range(f"{name}[{key!r}][0]", low, lo, hi)
            check_range(f"{name}[{key!r}][1]", high, lo, hi)
            if low > high:
                raise ConfigError(f"{name}[{key!r}]={pair!r}: low must not exceed high")
            ranges.append((key, low, high))
    return FaultDistribution(probability, tuple(ranges))

