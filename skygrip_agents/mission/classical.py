"""The classical expert for any SkyGrip env: the one-flower expert on a task, the mission expert on a mission."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym

import skygrip_env
from skygrip_agents.expert import ExpertAgent, settings_for_env
from skygrip_agents.mission.expert import MissionExpert

__all__ = ["ClassicalExpert", "classical_expert"]


def classical_expert(env: gym.Env, perception: str = "classical", **overrides: Any) -> ExpertAgent | MissionExpert:
    """The expert for ``env``: a :class:`~skygrip_agents.expert.ExpertAgent` with its task's preset
    (:func:`~skygrip_agents.expert.settings_for_env`), or on a mission (SkyGrip-Pollinate) a
    :class:`MissionExpert` flying Approach's. The env's ``standoff`` and ``perception`` (the detector
    in ``obs_mode="rgbd"``) are set; ``overrides`` are further ExpertSettings fields."""
    unwrapped = env.unwrapped
    fields = {"standoff": unwrapped.standoff, "perception": perception, **overrides}
    if isinstance(unwrapped, skygrip_env.PollinateEnv):  # flower after flower (an env made, so loaded)
        return MissionExpert.for_env(env, settings=settings_for_env("SkyGrip-Approach-v0", **fields))
    return ExpertAgent.for_env(env.spec.id if env.spec else "", unwrapped.obs_mode, unwrapped.action_mode,
                               control_dt=unwrapped.control_dt, image_size=unwrapped.image_size, **fields)


@dataclass(frozen=True)
class ClassicalExpert:
    """A picklable factory of :func:`classical_expert` (an :class:`~skygrip_agents.evaluation.AgentFactory`):
    ``overrides`` as ``(field, value)`` pairs, reported as ``name``."""

    name: str = "expert"
    perception: str = "classical"
    overrides: tuple[tuple[str, Any], ...] = ()

    def __call__(self, env: gym.Env) -> ExpertAgent | MissionExpert:
        return classical_expert(env, self.perception, **dict(self.overrides))
