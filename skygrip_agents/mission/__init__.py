"""The mission layer: every flower of SkyGrip-Pollinate-v0, one after another, with the one-flower expert.

* :class:`MissionExpert` (:mod:`~skygrip_agents.mission.expert`): TRANSIT, POLLINATE, SCAN, FINISHED;
* :class:`MissionSettings` (:mod:`~skygrip_agents.mission.settings`);
* routes between flowers clear of the benches (:mod:`~skygrip_agents.mission.route`);
* the rgbd patrol of the farm's aisles (:mod:`~skygrip_agents.mission.patrol`);
* :func:`classical_expert` (:mod:`~skygrip_agents.mission.classical`): the classical expert for any
  env, one flower or a mission, and :class:`ClassicalExpert`, its picklable factory.

"Mission" means the multi-flower episode here, as in :mod:`skygrip_env` (``MISSION_IDS``).
"""

from __future__ import annotations

from skygrip_agents.mission.classical import ClassicalExpert, classical_expert
from skygrip_agents.mission.expert import KnownFlower, MissionExpert, MissionPhase
from skygrip_agents.mission.patrol import patrol_legs
from skygrip_agents.mission.route import LAYOUTS, RouteFollower, plan_route, route_length
from skygrip_agents.mission.settings import MissionSettings

__all__ = ["LAYOUTS", "ClassicalExpert", "KnownFlower", "MissionExpert", "MissionPhase", "MissionSettings",
           "RouteFollower", "classical_expert", "patrol_legs", "plan_route", "route_length"]
