"""The one-flower FSM (the paper's mission FSM): SEARCH -> APPROACH -> ALIGN -> HOLD -> DONE, plus RECOVER.

The machine is a pure function, :func:`transition`, of frozen values
(:class:`FSMState`, :class:`FSMInputs`, :class:`FSMConfig`); :class:`FlowerFSM`
wraps it with the current state and a transition log. It decides *what* to do;
the controllers decide *how* (scan pattern, standoff setpoints, MPPI, IK).

Modes and their exits, checked in the order listed (safety first; at most
one transition per call)::

    SEARCH    target acquired                              -> APPROACH
              search_timeout passed (once)                 -> SEARCH (flag set)
    APPROACH  too close | target lost | approach_timeout   -> RECOVER
              uav_to_standoff < approach_tol and
              uav_speed < v_tol and
              heading_error < align_heading_tol            -> ALIGN
    ALIGN     too close | target lost                      -> RECOVER
              ee_error > align_recover_tol | align_timeout -> RECOVER
              ee_error < hold_tol                          -> HOLD
    HOLD      too close | target lost                      -> RECOVER
              ee_error > hold_exit_tol                     -> ALIGN
              held for hold_duration                       -> DONE
    DONE      too close | target lost                      -> RECOVER
              ee_error > done_exit_tol                     -> ALIGN
    RECOVER   recover_min_time passed and clear:
                target acquired                            -> APPROACH
                target lost                                -> SEARCH
              recover_timeout passed                       -> SEARCH

* *acquired*: ``target_known``, ``target_confidence >= min_confidence`` and
  ``time_since_seen <= lost_timeout``; *lost*: not ``target_known`` or
  ``time_since_seen > lost_timeout``. The confidence threshold applies only
  on acquisition, which gives hysteresis.
* *too close*: ``body_clearance < min_body_clearance``, ``ee_clearance <
  min_ee_clearance`` or ``planned_ee_clearance < min_planned_ee_clearance`` (the
  clearance the controller's plan predicts; 0, the default, turns this off); *clear*:
  the body's and the end-effector's clearances exceed their minimum by ``clearance_margin``
  and the planned one is not below its minimum.
* ``hold_tol <= hold_exit_tol`` is the HOLD hysteresis band.
* DONE means the hold was achieved (``FSMState.completed`` stays True from
  then on); the controller keeps tracking exactly as in HOLD, because the
  env's success needs the EE kept within 5 cm. If a disturbance pushes the
  error past ``done_exit_tol`` the machine re-aligns (ALIGN -> HOLD -> DONE).
* A SEARCH timeout does not change the mode (there is nothing safer to do
  than keep scanning); it sets ``FSMState.search_timed_out`` so the agent can
  widen its scan or give up.

Times are in s (the caller's clock, e.g. the env's simulated time), lengths
in m, speeds in m/s.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace
from typing import NamedTuple

from skygrip_agents.common.settings import Settings, real, setting
from skygrip_agents.common.validation import FINITE, above, errors_as
from skygrip_env import ConfigError, SkyGripError, check_bool, check_range

__all__ = [
    "FSMConfig",
    "FSMConfigError",
    "FSMInputError",
    "FSMInputs",
    "FSMState",
    "FlowerFSM",
    "Mode",
    "Transition",
    "transition",
]


class FSMConfigError(ConfigError):
    """An :class:`FSMConfig` parameter is out of its allowed range."""


class FSMInputError(SkyGripError, ValueError):
    """An :class:`FSMInputs` value is invalid, or time ran backwards."""


class Mode(str, enum.Enum):
    """Mission mode; the value is the name (``Mode.HOLD.value == "HOLD"``)."""

    SEARCH = "SEARCH"
    APPROACH = "APPROACH"
    ALIGN = "ALIGN"
    HOLD = "HOLD"
    DONE = "DONE"
    RECOVER = "RECOVER"

    def __str__(self) -> str:
        return self.value


_POSITIVE_FINITE = real(above(0.0), FINITE, "> 0, finite")
_FINITE = real(0.0, FINITE, ">= 0, finite")
_TIMEOUT = real(above(0.0), math.inf, "> 0 (inf: disabled)")
_ORDERED = real(-math.inf, math.inf, "a number; see the ordering rules")


@dataclass(frozen=True)
class FSMConfig(Settings):
    """Thresholds (m, m/s) and timeouts (s) of the one-flower FSM.

    Timeouts may be ``math.inf`` (disabled). Defaults suit the SkyGrip envs:
    success is the EE within 5 cm, the UAV body stays 0.10-0.30 m from the
    flower, the target sits 0.04 m off the flower surface. Ordering rules:
    ``hold_tol <= hold_exit_tol < inf``, ``hold_exit_tol <= done_exit_tol``,
    ``hold_exit_tol < align_recover_tol``, ``recover_min_time <= recover_timeout``.
    """

    error = FSMConfigError

    min_confidence: float = setting(0.5, real(0.0, 1.0), "detection confidence to acquire a target")
    lost_timeout: float = setting(1.0, _FINITE, "s without a sighting before the target counts as lost")
    approach_tol: float = setting(0.10, _POSITIVE_FINITE, "m, UAV to standoff to start ALIGN")
    v_tol: float = setting(0.20, _POSITIVE_FINITE, "m/s, UAV speed to start ALIGN")
    hold_tol: float = setting(0.03, _POSITIVE_FINITE, "m, EE error to enter HOLD")
    hold_exit_tol: float = setting(0.05, _ORDERED, "m, EE error to leave HOLD (>= hold_tol)")
    done_exit_tol: float = setting(0.10, _ORDERED, "m, EE error to leave DONE (>= hold_exit_tol)")
    align_recover_tol: float = setting(0.30, _ORDERED, "m, EE error in ALIGN that aborts to RECOVER")
    align_heading_tol: float = setting(math.pi, real(above(0.0), math.pi, "> 0 to pi"),
                                       "rad, heading error to start ALIGN (the arm reaches in the body's "
                                       "y-z plane)")
    hold_duration: float = setting(2.0, _POSITIVE_FINITE, "s in HOLD before DONE")
    min_body_clearance: float = setting(0.06, _FINITE, "m, UAV body to flower surface")
    min_ee_clearance: float = setting(0.015, _FINITE, "m, EE to flower surface")
    min_planned_ee_clearance: float = setting(0.0, _FINITE, "m, the least EE clearance the controller's plan "
                                                            "may predict (0: off)")
    clearance_margin: float = setting(0.03, _FINITE, "m, extra clearance to leave RECOVER")
    search_timeout: float = setting(30.0, _TIMEOUT, "s")
    approach_timeout: float = setting(30.0, _TIMEOUT, "s")
    align_timeout: float = setting(15.0, _TIMEOUT, "s")
    recover_min_time: float = setting(1.0, _TIMEOUT, "s in RECOVER before it may end")
    recover_timeout: float = setting(10.0, _ORDERED, "s (>= recover_min_time)")

    def check(self) -> None:
        # Hysteresis bands and timeouts bounded by another parameter.
        ordered = (
            ("hold_exit_tol", self.hold_tol, FINITE, "hold_tol <= hold_exit_tol < inf"),
            ("done_exit_tol", self.hold_exit_tol, math.inf, "hold_exit_tol <= done_exit_tol"),
            ("align_recover_tol", above(self.hold_exit_tol), math.inf, "hold_exit_tol < align_recover_tol"),
            ("recover_timeout", self.recover_min_time, math.inf, "recover_min_time <= recover_timeout"),
        )
        for name, low, high, rule in ordered:
            with errors_as(FSMConfigError, rule):
                check_range(f"FSMConfig.{name}", getattr(self, name), low, high)


@dataclass(frozen=True)
class FSMInputs:
    """What one transition needs, measured at time ``t``.

    Unknown distances default to ``math.inf`` (never close, never aligned).

    Attributes:
        t: time, s (monotonic, the same clock as ``FSMState.entered_at``).
        target_known: a target estimate exists (possibly from memory).
        target_confidence: detection confidence of the estimate, [0, 1].
        time_since_seen: time since the target was last detected, s (0 when visible).
        ee_error: EE to target estimate, m.
        uav_to_standoff: UAV to its desired standoff position, m.
        uav_speed: UAV speed, m/s.
        body_clearance: UAV body (rotors included) to the flower surface, m.
        ee_clearance: EE to the flower surface, m.
        planned_ee_clearance: the least EE clearance to the flower surface along the
            controller's plan, m (inf: no plan or no flower).
        heading_error: |heading - the heading facing the flower|, rad (0 when unknown).
    """

    t: float
    target_known: bool = False
    target_confidence: float = 0.0
    time_since_seen: float = math.inf
    ee_error: float = math.inf
    uav_to_standoff: float = math.inf
    uav_speed: float = 0.0
    body_clearance: float = math.inf
    ee_clearance: float = math.inf
    planned_ee_clearance: float = math.inf
    heading_error: float = 0.0

    def __post_init__(self) -> None:
        with errors_as(FSMInputError):
            check_range("FSMInputs.t", self.t, -FINITE, FINITE)
            check_bool("FSMInputs.target_known", self.target_known)
            check_range("FSMInputs.target_confidence", self.target_confidence, 0.0, 1.0)
            for name in ("time_since_seen", "ee_error", "uav_to_standoff", "uav_speed", "body_clearance",
                         "ee_clearance", "heading_error"):
                check_range(f"FSMInputs.{name}", getattr(self, name), 0.0, math.inf)  # inf: unknown
            # A plan may predict the end-effector behind the flower's surface: any real number.
            check_range("FSMInputs.planned_ee_clearance", self.planned_ee_clearance, -math.inf, math.inf)


@dataclass(frozen=True)
class FSMState:
    """Immutable FSM state.

    Attributes:
        mode: current mode.
        entered_at: time the mode was entered, s.
        hold_start: time the current HOLD began, s (None outside HOLD).
        completed: a hold of ``hold_duration`` was achieved (stays True).
        search_timed_out: SEARCH ran past ``search_timeout`` (cleared on leaving).
        reason: why the last transition happened ("" for the initial state).
    """

    mode: Mode = Mode.SEARCH
    entered_at: float = 0.0
    hold_start: float | None = None
    completed: bool = False
    search_timed_out: bool = False
    reason: str = ""


def _enter(state: FSMState, mode: Mode, t: float, reason: str) -> FSMState:
    return replace(
        state,
        mode=mode,
        entered_at=t,
        hold_start=t if mode is Mode.HOLD else None,
        completed=state.completed or mode is Mode.DONE,
        search_timed_out=False,
        reason=reason,
    )


def _too_close(i: FSMInputs, c: FSMConfig) -> str | None:
    if i.body_clearance < c.min_body_clearance:
        return f"body_clearance {i.body_clearance:.3f} m < min_body_clearance"
    if i.ee_clearance < c.min_ee_clearance:
        return f"ee_clearance {i.ee_clearance:.3f} m < min_ee_clearance"
    if c.min_planned_ee_clearance > 0.0 and i.planned_ee_clearance < c.min_planned_ee_clearance:
        return f"planned_ee_clearance {i.planned_ee_clearance:.3f} m < min_planned_ee_clearance"
    return None


def _clear(i: FSMInputs, c: FSMConfig) -> bool:
    return (
        i.body_clearance >= c.min_body_clearance + c.clearance_margin
        and i.ee_clearance >= c.min_ee_clearance + c.clearance_margin
        and (c.min_planned_ee_clearance == 0.0 or i.planned_ee_clearance >= c.min_planned_ee_clearance)
    )


def _lost(i: FSMInputs, c: FSMConfig) -> str | None:
    if not i.target_known:
        return "target unknown"
    if i.time_since_seen > c.lost_timeout:
        return f"target unseen for {i.time_since_seen:.2f} s > lost_timeout"
    return None


def _acquired(i: FSMInputs, c: FSMConfig) -> bool:
    return _lost(i, c) is None and i.target_confidence >= c.min_confidence


def transition(state: FSMState, inputs: FSMInputs, config: FSMConfig) -> FSMState:
    """Next FSM state; pure (no side effects, equal arguments give equal results).

    At most one transition happens per call. Returns ``state`` itself when
    nothing changes.

    Raises:
        FSMInputError: ``inputs.t`` is earlier than ``state.entered_at``.
    """
    i, c, t = inputs, config, inputs.t
    if t < state.entered_at:
        raise FSMInputError(
            f"FSMInputs.t={t!r} is before the mode was entered at {state.entered_at!r}; "
            "time must not run backwards"
        )
    elapsed = t - state.entered_at
    mode = state.mode

    if mode is Mode.SEARCH:
        if _acquired(i, c):
            return _enter(state, Mode.APPROACH, t, "target acquired")
        if elapsed >= c.search_timeout and not state.search_timed_out:
            return replace(state, search_timed_out=True, reason="search_timeout passed")
        return state

    if mode is Mode.RECOVER:
        if elapsed >= c.recover_min_time and _clear(i, c):
            if _acquired(i, c):
                return _enter(state, Mode.APPROACH, t, "clear and target acquired")
            lost = _lost(i, c)
            if lost is not None:
                return _enter(state, Mode.SEARCH, t, f"clear, {lost}")
        if elapsed >= c.recover_timeout:
            return _enter(state, Mode.SEARCH, t, "recover_timeout passed")
        return state

    # APPROACH, ALIGN, HOLD, DONE: safety first.
    unsafe = _too_close(i, c) or _lost(i, c)
    if unsafe is not None:
        return _enter(state, Mode.RECOVER, t, unsafe)
    error = f"ee_error {i.ee_error:.3f} m"

    if mode is Mode.APPROACH:
        if elapsed >= c.approach_timeout:
            return _enter(state, Mode.RECOVER, t, "approach_timeout passed")
        facing = i.heading_error < c.align_heading_tol
        if i.uav_to_standoff < c.approach_tol and i.uav_speed < c.v_tol and facing:
            return _enter(state, Mode.ALIGN, t, "at standoff, slow and facing the flower")
        return state

    if mode is Mode.ALIGN:
        if i.ee_error > c.align_recover_tol:
            return _enter(state, Mode.RECOVER, t, f"{error} > align_recover_tol")
        if elapsed >= c.align_timeout:
            return _enter(state, Mode.RECOVER, t, "align_timeout passed")
        if i.ee_error < c.hold_tol:
            return _enter(state, Mode.HOLD, t, f"{error} < hold_tol")
        return state

    if mode is Mode.HOLD:
        if i.ee_error > c.hold_exit_tol:
            return _enter(state, Mode.ALIGN, t, f"{error} > hold_exit_tol")
        hold_start = state.entered_at if state.hold_start is None else state.hold_start
        if t - hold_start >= c.hold_duration:
            return _enter(state, Mode.DONE, t, "held for hold_duration")
        return state

    # DONE: keep holding; re-align only after a large disturbance.
    if i.ee_error > c.done_exit_tol:
        return _enter(state, Mode.ALIGN, t, f"{error} > done_exit_tol")
    return state


class Transition(NamedTuple):
    """One logged mode change."""

    t: float
    from_mode: Mode
    to_mode: Mode
    reason: str


class FlowerFSM:
    """Stateful wrapper of :func:`transition` with a transition log.

    Example::

        fsm = FlowerFSM()
        seen = FSMInputs(
            t=0.0, target_known=True, target_confidence=0.9, time_since_seen=0.0
        )
        mode = fsm.step(seen)
        assert mode is Mode.APPROACH and fsm.log[-1].reason
    """

    def __init__(self, config: FSMConfig | None = None, *, t0: float = 0.0) -> None:
        self.config = FSMConfig() if config is None else config
        self.log: list[Transition] = []
        self.state = FSMState(entered_at=float(t0))
        self.reset(t0)

    def reset(self, t0: float = 0.0, mode: Mode = Mode.SEARCH) -> None:
        """Start a new mission at time ``t0`` (s) in ``mode``; clears the log."""
        self.state = FSMState(mode=Mode(mode), entered_at=float(t0))
        self.log = []

    @property
    def mode(self) -> Mode:
        """Current mode (``.value`` is its name)."""
        return self.state.mode

    def step(self, inputs: FSMInputs) -> Mode:
        """Advance one step with ``inputs``; logs and returns the (new) mode."""
        new = transition(self.state, inputs, self.config)
        if new.mode is not self.state.mode:
            self.log.append(Transition(inputs.t, self.state.mode, new.mode, new.reason))
        self.state = new
        return new.mode
