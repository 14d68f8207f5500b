"""Settings of the mission layer (SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from skygrip_agents.common.settings import Settings, integer, real, setting

__all__ = ["MissionSettings"]


@dataclass(frozen=True)
class MissionSettings(Settings):
    """Figures of :class:`~skygrip_agents.mission.MissionExpert` above the one-flower expert."""

    cruise_speed: float = setting(1.0, real(0.05, 3.0), "m/s along routes")
    scan_speed: float = setting(0.8, real(0.05, 3.0), "m/s along a patrol sweep (rgbd)")
    cruise_altitude: float = setting(2.3, real(0.5, 2.8), "m, layout='random': above every flower head "
                                                          "(1.9 m at most)")
    scan_altitude: float = setting(1.5, real(0.5, 2.8), "m, the patrol's height: the arm camera (0.29 m "
                                                        "lower) sees both tiers")
    flower_timeout: float = setting(25.0, real(1.0, 600.0), "s on one flower before moving on (retried later)")
    merge_distance: float = setting(0.4, real(0.01, 2.0), "m, a sighting this close to a known flower is that "
                                                          "flower (farm flowers stand >= 0.6 m apart)")
    min_hits: int = setting(8, integer(1, 1000), "sightings before a flower enters the map")
    min_confidence: float = setting(0.5, real(0.0, 1.0), "track confidence before a flower enters the map")
    yaw_rate: float = setting(1.0, real(0.05, 5.0), "rad/s, the fastest the heading reference turns")
    yaw_tol: float = setting(math.radians(10.0), real(0.001, math.pi), "rad, a route ends (the flower is "
                                                                       "handed over) with the heading this close")
    max_normal_error: float = setting(math.radians(45.0), real(0.0, math.pi),
                                      "rad, a sighting whose normal is further off its aisle (or level) is a ghost")
    max_slot_error: float = setting(0.12, real(0.0, 10.0), "m, farm: a flower stands at a documented slot "
                                                           "(skygrip_env.farm_layout.slot_error)")
