"""Settings of the classical expert, and the per-task presets.

:class:`ExpertSettings` holds every figure the expert uses (SI units, world
frame); it is frozen and validated on construction. :data:`TASK_PRESETS` is the
one place that says what a task changes in them, and :func:`settings_for_env`
applies it::

    settings = settings_for_env("SkyGrip-Hover-v0", solve_every=3)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from skygrip_agents.fsm import FSMConfig
from skygrip_agents.mppi import MPPICost, MPPISettings
from skygrip_agents.perception.detection import DETECTOR_KINDS
from skygrip_env import (
    HOVER_NORMAL,
    HOVER_TARGET,
    ConfigError,
    check_bool,
    check_choice,
    check_int,
    check_range,
)
from skygrip_env import robot_spec as spec

__all__ = ["TASK_PRESETS", "ExpertSettings", "preset_for_env", "settings_for_env"]


@dataclass(frozen=True)
class ExpertSettings:
    """Settings of :class:`~skygrip_agents.ExpertAgent` (SI units, world frame)."""

    # MPPICost's clearance barriers act once the expert gives MPPI the flower's plane.
    mppi: MPPISettings = field(default_factory=MPPISettings)
    # ALIGN starts at the pre-standoff point, approach_offset (+ arm) away from the target.
    # RECOVER at 2 cm of end-effector clearance: the plate's edges reach ~0.5 cm further.
    # ALIGN only within 10 deg of facing the flower (the arm reaches in the body's y-z plane).
    # RECOVER, too, when MPPI's last plan expects the plate within 1.5 cm of the flower's plane
    # in the next planned_clearance_time (ExpertAgent: MPPI.plan_clearance; with the barriers on
    # or off): a gust the plan cannot hold shows there a step or more before the clearance falls.
    # Development seeds 9000-9599, Align, wind 2 + 1.5 m/s: 558/600 with 5 contacts -> 554/600
    # with 1 (looking over the whole horizon; the one left started in a gust, see escape_swing).
    fsm: FSMConfig = field(default_factory=lambda: FSMConfig(align_recover_tol=0.6, min_ee_clearance=0.02,
                                                             align_heading_tol=math.radians(10.0),
                                                             min_planned_ee_clearance=0.015))
    free_space_target: bool = False  # Hover: no flower behind the target, no clearance checks
    # (position (m), unit normal) of a target known in advance (Hover's), used when the
    # observation holds none (obs_mode="rgbd"); None: perceive it.
    fixed_target: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    solve_every: int = 1  # MPPI solves every N steps; feedback / plan rows in between (N <= 1000)
    standoff: float = 0.04  # m, env's target standoff: pollination point = target - standoff n
    approach_offset: float = 0.3  # m, pre-standoff point out along the normal
    carrot_distance: float = 0.8  # m, farthest the reference may run ahead of the UAV
    approach_speed: float = 1.0  # m/s, reference speed toward the pre-standoff point
    align_speed: float = 0.2  # m/s, reference speed in the final approach (no overshoot into the flower)
    # External-force observer gain per step: 0.15 was slow in strong gusts, 0.6 noisy with state noise.
    disturbance_gain: float = 0.3
    max_disturbance: float = 4.0  # N
    arm_integral_gain: float = 3.0  # 1/s, joint-error integrator
    search_yaw_rate: float = 0.7  # rad/s
    # The camera cannot tilt (the arm only rolls it), so SEARCH flies to a height whose
    # +-29 deg vertical view covers the farm's flower heights (0.9-1.7 m) from 1 m away.
    search_altitude: float = 1.55  # m, UAV height while searching
    recover_backoff: float = 0.4  # m along the normal
    # RECOVER climbs this far first and backs off only once the end-effector is above the
    # flower: climbing needs no pitch, and pitching nose-up to back off swings the arm's
    # tip (0.29 m below the body) toward the flower. 0: straight out.
    recover_climb: float = 0.25  # m
    # RECOVER's climb as a reflex, not through MPPI: level attitude and this upward
    # acceleration (m/s^2) until the end-effector is above the target. Resisting a push toward
    # the flower takes a lean that swings the arm's tip into it; a level climb lifts the plate
    # over the head instead (development seeds: MPPI's climb leaned 9 deg in 0.1 s). 0: MPPI climbs.
    escape_accel: float = 14.0
    # s: how far along MPPI's plan the FSM's planned clearance (fsm.min_planned_ee_clearance)
    # looks. A plan's last rows are its least settled: in calm air the plate's least clearance
    # over the whole 0.6 s horizon dipped to 1.2 cm at its end (development seed 3259) with the
    # plate holding at 3.9 cm, where a gust the plan could not hold showed 0.1-0.14 s ahead.
    # Over the whole horizon 80 of 300 default Align episodes (3000-3299) entered RECOVER on the
    # plan, median final error 0.99 -> 1.15 cm; over 0.2 s 2 of 300, 0.99 cm.
    planned_clearance_time: float = 0.2
    # rad: ... and swings the arm this far aside (joint 1, toward the side of the target the plate
    # is on) while it starts with the plate in front of the flower, within 20 cm across its normal
    # and 8 cm along it: the swing moves the plate across the flower's face, where the climb alone
    # sweeps it up across the head. 0: the arm hangs straight, as in every mode but ALIGN, HOLD and
    # DONE. Development seeds 9000-9599, Align, with the planned clearance (0.2 s): wind 2 + 1.5
    # m/s 556/600, wind 3 + 1 m/s 579/600, no contacts (without both: 558/600 with 5 contacts,
    # 579/600 with 2); default Align 3000-3299 300/300, median final error 0.99 cm either way.
    escape_swing: float = 0.5
    # The FSM's end-effector clearance counts the lean a push toward the flower will take
    # (Guidance.lean_swing), times this factor: RECOVER then starts before the lean swings the
    # arm's tip in (MPPI's lean overshoots, and gusts grow). 0: off.
    lean_lookahead: float = 1.5
    # Holds this far out along the normal from the target: gusts push the UAV (and the
    # end-effector, which the arm cannot move along body x) toward the flower.
    hold_backoff: float = 0.0  # m
    # N: MPPI's clearance barriers (MPPICost ee/body/approach_barrier) fade in between these
    # low-passed disturbance magnitudes: off in calm air (a one-sided cost biases the plan
    # away from the flower, ~1 cm of precision), full in wind. (0, 0): always full.
    barrier_wind: tuple[float, float] = (0.35, 0.7)
    # ... and further out in wind: gust_backoff (m per N of the disturbance estimate's
    # magnitude, Guidance.wind_level) more, up to max_backoff in all. 0: off (0.02 did not
    # lower the contacts in wind on development seeds; the barriers do).
    gust_backoff: float = 0.0  # m/N
    max_backoff: float = 0.04  # m
    # ... and this many times the swing of the arm's tip that a push *away* from the flower's
    # lean will unwind when the push dies (Guidance.observe_unwind), faded in as the barriers
    # are: leaning toward the flower against a gust swings the tip out, leveling after it
    # swings the tip back in while the body, still leaning, closes in. 0: off. Development
    # seeds 4000-4299 (Align, wind 2 + 1.5 m/s): 4 contacts -> 1 (90.3% -> 91.3% success);
    # 4000-4199 Approach in that wind 1 -> 0 (98.5% either way), Align in wind 3 + 1 m/s 0 -> 0
    # (98.5% -> 98.0%). 1.5: the same contacts, success down 2-3.5 points.
    unwind_backoff: float = 1.0
    # N: the wind level the barriers' fade (Guidance.wind_fade) assumes at an episode's start,
    # before the disturbance observer has seen anything; it decays with time constant
    # wind_prior_time (s): full for ~0.1 s, off by ~0.3 s in calm air. 0: calm until shown wind.
    # Development seeds 4000-4299 (Align, wind 2 + 1.5 m/s): 1 contact -> 0 (91.3% -> 92.0%);
    # default Align 3000-3099 100%, 0.94 cm median (0.95 without). A slow prior (0.7 N decaying
    # as the wind level, ~2 s) also saved the contact, but held Align's default 2.48 cm out.
    wind_prior: float = 1.0
    wind_prior_time: float = 0.3
    # Largest command delay (agent steps) the expert estimates and predicts over
    # (skygrip_agents.delay); 0: assume none.
    max_delay: int = 6
    # Detector for obs_mode="rgbd" (a key of perception.DETECTOR_KINDS). Checked in every
    # obs mode, so a typo fails at once rather than on the first camera run.
    perception: str = "classical"
    # m: in obs_mode="rgbd" the perceived flower is taken to stand this much nearer, along its
    # normal, than perception places it: the expert aims, holds and measures its clearances
    # from that nearer flower. The camera's mounting is known only to about a centimetre, and
    # a mounting error moves every estimate alike (it does not average out over frames, and
    # the depth image cannot see it: the plate sits on the same link as the camera).
    # Development seeds 3000-3139 with a 1 cm / 1 deg mount error and image noise 8: Approach
    # 97.9% with 1 contact -> 99.3% with none (median error 2.01 -> 2.13 cm), Align 100% ->
    # 97.1% (4 time-outs, no contacts either way; 1.76 -> 2.02 cm); default rgbd (3000-3059)
    # Approach 100% either way, 1.01 -> 1.26 cm, Align 98.3% -> 100%, 0.99 -> 1.38 cm. 0: off.
    camera_margin: float = 0.01

    def __post_init__(self) -> None:
        if not isinstance(self.mppi, MPPISettings):
            raise ConfigError(f"mppi={self.mppi!r} must be an MPPISettings")
        if not isinstance(self.fsm, FSMConfig):
            raise ConfigError(f"fsm={self.fsm!r} must be an FSMConfig")
        check_bool("free_space_target", self.free_space_target)
        check_int("solve_every", self.solve_every, 1, 1000)
        check_range("standoff", self.standoff, 0.0, 0.3)
        check_range("approach_offset", self.approach_offset, 0.0, 2.0)
        check_range("carrot_distance", self.carrot_distance, 0.05, 10.0)
        check_range("approach_speed", self.approach_speed, 0.01, 5.0)
        check_range("align_speed", self.align_speed, 0.01, 5.0)
        check_range("escape_accel", self.escape_accel, 0.0, 15.0)
        check_range("escape_swing", self.escape_swing, 0.0, spec.JOINT_RANGE[1])
        check_range("planned_clearance_time", self.planned_clearance_time, 0.0, 10.0)
        check_range("lean_lookahead", self.lean_lookahead, 0.0, 5.0)
        check_range("disturbance_gain", self.disturbance_gain, 0.0, 1.0)
        check_range("max_disturbance", self.max_disturbance, 0.0, 20.0)
        check_range("arm_integral_gain", self.arm_integral_gain, 0.0, 100.0)
        check_range("search_yaw_rate", self.search_yaw_rate, 0.0, 2.0)
        check_range("search_altitude", self.search_altitude, 0.3, 2.8)
        check_range("recover_backoff", self.recover_backoff, 0.0, 2.0)
        check_range("recover_climb", self.recover_climb, 0.0, 1.0)
        check_range("hold_backoff", self.hold_backoff, 0.0, 0.04)
        if len(self.barrier_wind) != 2:
            raise ConfigError(f"barrier_wind={self.barrier_wind!r} must be (calm N, strong N)")
        check_range("barrier_wind[0]", self.barrier_wind[0], 0.0, 20.0)
        check_range("barrier_wind[1]", self.barrier_wind[1], self.barrier_wind[0], 20.0)
        check_range("gust_backoff", self.gust_backoff, 0.0, 1.0)
        check_range("max_backoff", self.max_backoff, 0.0, 0.04)
        check_range("unwind_backoff", self.unwind_backoff, 0.0, 5.0)
        check_range("wind_prior", self.wind_prior, 0.0, 20.0)
        check_range("wind_prior_time", self.wind_prior_time, 0.0, 10.0)
        check_int("max_delay", self.max_delay, 0, 20)
        check_choice("perception", self.perception, DETECTOR_KINDS)
        check_range("camera_margin", self.camera_margin, 0.0, 0.05)


#: What each task changes in :class:`ExpertSettings`, by env-id prefix (read-only).
#: A task not listed here (or an empty id) runs on the defaults.
TASK_PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    # Hover's target is a documented fixed point in free space: nothing to perceive (even
    # in obs_mode="rgbd"), no flower behind it, so no clearance to keep.
    "SkyGrip-Hover": MappingProxyType({
        "free_space_target": True,
        "fixed_target": (tuple(HOVER_TARGET), tuple(HOVER_NORMAL)),
    }),
    # Approach and Align perceive or observe a real flower: the defaults, and on Align MPPI
    # holds closer under the barriers (the position weight +100 times the barrier's scale; the
    # heading weight 24 keeps its ratio to it). Wind 2 + 1.5 m/s, development seeds 5000-5099:
    # Align 87/100 -> 94/100, 0 contacts either way; Approach 100/100 with 0 contacts ->
    # 99/100 with 1, so Approach keeps the defaults.
    "SkyGrip-Approach": MappingProxyType({}),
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

    ``overrides`` are :class:`ExpertSettings` fields (e.g. ``solve_every=3``); unknown
    names raise :class:`~skygrip_env.ConfigError` naming them.
    """
    valid = sorted(f.name for f in dataclasses.fields(ExpertSettings))
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise ConfigError(f"unknown ExpertSettings field(s) {unknown}; valid fields: {valid}")
    return ExpertSettings(**{**preset_for_env(env_id), **overrides})
