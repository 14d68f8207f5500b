"""Settings of the classical expert, and the per-task presets.

:class:`ExpertSettings` holds every figure the expert uses (SI units, world
frame); it is frozen and validated on construction. :data:`TASK_PRESETS` is the
one place that says what a task changes in them, and :func:`settings_for_env`
applies it::

    settings = settings_for_env("SkyGrip-Hover-v0", solve_every=3)

How the safety layers these settings tune work together is in the expert's docs
page; what was tried on the way to these values is in ``docs/changelog.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from skygrip_agents.common.settings import (
    Check,
    Settings,
    choice,
    flag,
    instance,
    integer,
    optional,
    real,
    real_pair,
    reals,
    setting,
)
from skygrip_agents.control import MPPICost, MPPISettings
from skygrip_agents.expert.fsm import FSMConfig
from skygrip_agents.perception import DETECTOR_KINDS
from skygrip_env import HOVER_NORMAL, HOVER_TARGET
from skygrip_env import robot_spec as spec

__all__ = ["TASK_PRESETS", "ExpertSettings", "preset_for_env", "settings_for_env"]

_POINT = reals([(-1e3, 1e3)] * 3)


def _check_fixed_target(name: str, value: Any) -> None:
    position, normal = value  # a (position, normal) pair; unpacking refuses anything else
    _POINT(f"{name}[0]", position)
    _POINT(f"{name}[1]", normal)


def _expert_fsm() -> FSMConfig:
    """The FSM as the expert flies it (FSMConfig's own defaults are the bare machine's)."""
    return FSMConfig(align_recover_tol=0.6, min_ee_clearance=0.02, align_heading_tol=math.radians(10.0),
                     min_planned_ee_clearance=0.015)


@dataclass(frozen=True)
class ExpertSettings(Settings):
    """Settings of :class:`~skygrip_agents.expert.ExpertAgent` (SI units, world frame)."""

    mppi: MPPISettings = setting(None, instance(MPPISettings), "the planner (its cost carries the clearance "
                                                               "barriers)", factory=MPPISettings)
    fsm: FSMConfig = setting(None, instance(FSMConfig), "the FSM: RECOVER at 2 cm of plate clearance, or when "
                                                        "the plan expects 1.5 cm; ALIGN facing within 10 deg",
                             factory=_expert_fsm)
    free_space_target: bool = setting(False, flag(), "no flower behind the target (Hover): no clearance checks")
    fixed_target: tuple[tuple[float, float, float], tuple[float, float, float]] | None = setting(
        None, optional(Check("(position m, unit normal)", _check_fixed_target)),
        "a target known in advance, used when the observation holds none (None: perceive it)")
    solve_every: int = setting(1, integer(1, 1000), "MPPI solves every N steps; feedback / plan rows between")
    standoff: float = setting(0.04, real(0.0, 0.3), "m, the env's standoff: pollination point = target - "
                                                    "standoff x normal")
    approach_offset: float = setting(0.3, real(0.0, 2.0), "m, the pre-standoff point out along the normal")
    carrot_distance: float = setting(0.8, real(0.05, 10.0), "m, farthest the reference may run ahead of the UAV")
    approach_speed: float = setting(1.0, real(0.01, 5.0), "m/s, reference speed toward the pre-standoff point")
    align_speed: float = setting(0.2, real(0.01, 5.0), "m/s, reference speed in the final approach")
    disturbance_gain: float = setting(0.3, real(0.0, 1.0), "share of the force miss the observer takes per step")
    max_disturbance: float = setting(4.0, real(0.0, 20.0), "N, bound on the disturbance estimate")
    arm_integral_gain: float = setting(3.0, real(0.0, 100.0), "1/s, the arm's joint-error integrator")
    search_yaw_rate: float = setting(0.7, real(0.0, 2.0), "rad/s, SEARCH's turn")
    search_altitude: float = setting(1.55, real(0.3, 2.8), "m, SEARCH's height (the camera's view then spans "
                                                           "the flower heights from 1 m)")
    recover_backoff: float = setting(0.4, real(0.0, 2.0), "m, RECOVER's back-off along the normal")
    recover_climb: float = setting(0.25, real(0.0, 1.0), "m, RECOVER climbs this far before backing off "
                                                         "(0: straight out)")
    escape_accel: float = setting(14.0, real(0.0, 15.0), "m/s^2, RECOVER's climb as a level reflex outside "
                                                         "MPPI (0: MPPI climbs)")
    planned_clearance_time: float = setting(0.2, real(0.0, 10.0), "s, how far along MPPI's plan the FSM's "
                                                                  "planned clearance looks")
    escape_swing: float = setting(0.5, real(0.0, float(spec.JOINT_RANGE[1])),
                                  "rad, RECOVER's climb swings joint 1 this far aside near the flower's face "
                                  "(0: off)")
    lean_lookahead: float = setting(1.5, real(0.0, 5.0), "the FSM's clearance counts this times the lean a "
                                                         "push toward the flower will take (0: off)")
    hold_backoff: float = setting(0.0, real(0.0, 0.04), "m, ALIGN and HOLD aim this far out along the normal")
    barrier_wind: tuple[float, float] = setting((0.35, 0.7), real_pair(0.0, 20.0),
                                                "N, MPPI's barriers fade in between these disturbance levels "
                                                "((0, 0): always full)")
    gust_backoff: float = setting(0.0, real(0.0, 1.0), "m/N, further hold-out per N of wind level (0: off)")
    max_backoff: float = setting(0.04, real(0.0, 0.04), "m, the most hold_backoff + gust_backoff add up to")
    unwind_backoff: float = setting(1.0, real(0.0, 5.0), "hold out this times the swing a push away from the "
                                                         "flower will unwind (0: off)")
    wind_prior: float = setting(1.0, real(0.0, 20.0), "N, the wind level the barriers' fade assumes at the "
                                                      "start (0: calm until shown wind)")
    wind_prior_time: float = setting(0.3, real(0.0, 10.0), "s, the decay time of wind_prior")
    max_delay: int = setting(6, integer(0, 20), "agent steps, the largest command delay estimated (0: none)")
    perception: str = setting("classical", choice(DETECTOR_KINDS), "the detector in obs_mode='rgbd'")
    camera_margin: float = setting(0.01, real(0.0, 0.05), "m, in rgbd the flower is taken this much nearer "
                                                          "than seen (the camera mount's uncertainty)")


#: What each task changes in :class:`ExpertSettings`, by env-id prefix (read-only).
#: A task not listed here (or an empty id) runs on the defaults.
TASK_PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    # A documented fixed point in free space: nothing to perceive, no flower behind it.
    "SkyGrip-Hover": MappingProxyType({
        "free_space_target": True,
        "fixed_target": (tuple(HOVER_TARGET), tuple(HOVER_NORMAL)),
    }),
    "SkyGrip-Approach": MappingProxyType({}),
    # Align holds closer under the barriers (position weight +100 x the barrier's scale).
    "SkyGrip-Align": MappingProxyType({
        "mppi": MPPISettings(cost=MPPICost(barrier_position=100.0, barrier_yaw=24.0)),
    }),
})


def preset_for_env(env_id: str) -> dict[str, Any]:
    """The :data:`TASK_PRESETS` entry whose prefix starts ``env_id`` (``{}`` if none)."""
    for prefix, preset in TASK_PRESETS.items():
        if env_id.startswith(prefix):
            return dict(preset)
    return {}


def settings_for_env(env_id: str = "", **overrides: Any) -> ExpertSettings:
    """:class:`ExpertSettings` for ``env_id``: its task preset, then ``overrides`` on top.

    ``overrides`` are :class:`ExpertSettings` fields (e.g. ``solve_every=3``); an unknown
    name raises :class:`~skygrip_env.ConfigError` naming it (with a "did you mean" hint).
    """
    return ExpertSettings.from_mapping({**preset_for_env(env_id), **overrides})
