"""Mission FSM: every transition and guard, hysteresis, timeouts, purity."""

from __future__ import annotations

import copy
import dataclasses
import math

import pytest

from skygrip_agents.expert import (
    FlowerFSM,
    FSMConfig,
    FSMConfigError,
    FSMInputError,
    FSMInputs,
    FSMState,
    Mode,
    Transition,
    transition,
)
from skygrip_env import SkyGripError

CFG = FSMConfig()


_SEEN = FSMInputs(
    t=0.0,
    target_known=True,
    target_confidence=0.9,
    time_since_seen=0.0,
    ee_error=0.2,
    uav_to_standoff=1.0,
    uav_speed=0.5,
    body_clearance=0.5,
    ee_clearance=0.3,
)


def seen(t: float, **kw) -> FSMInputs:
    """Inputs with the target in view, confident, far from the flower."""
    return dataclasses.replace(_SEEN, t=t, **kw)


def at(mode: Mode, t: float = 0.0, **kw) -> FSMState:
    hold_start = t if mode is Mode.HOLD else None
    return FSMState(mode=mode, entered_at=t, hold_start=hold_start, **kw)


def step(state: FSMState, inputs: FSMInputs, config: FSMConfig = CFG) -> FSMState:
    return transition(state, inputs, config)


# --- SEARCH -------------------------------------------------------------


def test_search_stays_without_target():
    s = at(Mode.SEARCH)
    assert step(s, FSMInputs(t=1.0)) is s


@pytest.mark.parametrize(
    ("kw", "expected"),
    [
        ({}, Mode.APPROACH),
        ({"target_confidence": 0.49}, Mode.SEARCH),
        ({"target_confidence": 0.5}, Mode.APPROACH),
        ({"target_known": False}, Mode.SEARCH),
        ({"time_since_seen": 1.5}, Mode.SEARCH),  # a stale estimate is not acquisition
    ],
)
def test_search_acquisition_guard(kw, expected):
    assert step(at(Mode.SEARCH), seen(0.1, **kw)).mode is expected


def test_search_timeout_sets_flag_once_and_keeps_searching():
    s = at(Mode.SEARCH)
    s = step(s, FSMInputs(t=CFG.search_timeout - 0.01))
    assert s.mode is Mode.SEARCH and not s.search_timed_out
    s = step(s, FSMInputs(t=CFG.search_timeout))
    assert s.mode is Mode.SEARCH and s.search_timed_out and s.entered_at == 0.0
    assert step(s, FSMInputs(t=CFG.search_timeout + 5)) is s
    s = step(s, seen(CFG.search_timeout + 6))
    assert s.mode is Mode.APPROACH and not s.search_timed_out


# --- APPROACH -----------------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "expected"),
    [
        ({}, Mode.APPROACH),
        ({"uav_to_standoff": 0.05, "uav_speed": 0.1}, Mode.ALIGN),
        ({"uav_to_standoff": 0.05, "uav_speed": 0.3}, Mode.APPROACH),  # too fast
        ({"uav_to_standoff": 0.12, "uav_speed": 0.1}, Mode.APPROACH),  # too far
        ({"body_clearance": 0.05}, Mode.RECOVER),
        ({"ee_clearance": 0.01}, Mode.RECOVER),
        ({"time_since_seen": 1.01}, Mode.RECOVER),
        ({"time_since_seen": 1.0}, Mode.APPROACH),  # lost only *after* lost_timeout
        ({"target_known": False}, Mode.RECOVER),
        (
            {"target_confidence": 0.1},
            Mode.APPROACH,
        ),  # confidence matters only to acquire
        # Safety wins over a simultaneous arrival.
        (
            {"uav_to_standoff": 0.0, "uav_speed": 0.0, "body_clearance": 0.0},
            Mode.RECOVER,
        ),
    ],
)
def test_approach_guards(kw, expected):
    assert step(at(Mode.APPROACH), seen(1.0, **kw)).mode is expected


def test_approach_timeout():
    s = at(Mode.APPROACH, t=2.0)
    assert step(s, seen(2.0 + CFG.approach_timeout - 0.01)).mode is Mode.APPROACH
    s = step(s, seen(2.0 + CFG.approach_timeout))
    assert s.mode is Mode.RECOVER and "approach_timeout" in s.reason


def test_align_waits_until_the_vehicle_faces_the_flower():
    """The arm reaches in the body's y-z plane: turned away, its reach moves the end-effector
    along the flower's normal, so ALIGN starts only within align_heading_tol of facing it."""
    cfg = FSMConfig(align_heading_tol=math.radians(10.0))
    arrived = dict(uav_to_standoff=0.0, uav_speed=0.0)
    turned = step(at(Mode.APPROACH), seen(1.0, heading_error=math.radians(16.0), **arrived), cfg)
    assert turned.mode is Mode.APPROACH
    facing = step(at(Mode.APPROACH), seen(1.0, heading_error=math.radians(9.0), **arrived), cfg)
    assert facing.mode is Mode.ALIGN and "facing" in facing.reason
    ungated = step(at(Mode.APPROACH), seen(1.0, heading_error=3.0, **arrived))  # the default has no gate
    assert ungated.mode is Mode.ALIGN
    with pytest.raises(FSMConfigError):
        FSMConfig(align_heading_tol=0.0)
    with pytest.raises(FSMInputError):
        seen(1.0, heading_error=-0.1)


# --- ALIGN --------------------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "expected"),
    [
        ({"ee_error": 0.2}, Mode.ALIGN),
        ({"ee_error": 0.029}, Mode.HOLD),
        ({"ee_error": 0.03}, Mode.ALIGN),  # strict
        ({"ee_error": 0.31}, Mode.RECOVER),
        ({"ee_error": 0.01, "ee_clearance": 0.005}, Mode.RECOVER),
        ({"ee_error": 0.01, "target_known": False}, Mode.RECOVER),
    ],
)
def test_align_guards(kw, expected):
    assert step(at(Mode.ALIGN), seen(1.0, **kw)).mode is expected


def test_align_timeout():
    s = at(Mode.ALIGN, t=1.0)
    assert step(s, seen(1.0 + CFG.align_timeout - 0.01)).mode is Mode.ALIGN
    assert step(s, seen(1.0 + CFG.align_timeout)).mode is Mode.RECOVER


def test_entering_hold_starts_the_hold_timer():
    s = step(at(Mode.ALIGN), seen(3.0, ee_error=0.01))
    assert s.mode is Mode.HOLD and s.hold_start == 3.0 and s.entered_at == 3.0


# --- HOLD and DONE ------------------------------------------------------


def test_hold_hysteresis_band():
    s = at(Mode.HOLD, t=10.0)
    # Inside the band [hold_tol, hold_exit_tol] HOLD stays (ALIGN would not enter HOLD).
    for err in (0.0, 0.03, 0.04, 0.05):
        assert step(s, seen(10.5, ee_error=err)).mode is Mode.HOLD
        assert step(at(Mode.ALIGN), seen(0.5, ee_error=err)).mode is (
            Mode.HOLD if err < CFG.hold_tol else Mode.ALIGN
        )
    out = step(s, seen(10.5, ee_error=0.051))
    assert out.mode is Mode.ALIGN and out.hold_start is None


def test_hold_for_duration_then_done():
    s = at(Mode.HOLD, t=10.0)
    s = step(s, seen(10.0 + CFG.hold_duration - 0.01, ee_error=0.04))
    assert s.mode is Mode.HOLD
    s = step(s, seen(10.0 + CFG.hold_duration, ee_error=0.04))
    assert s.mode is Mode.DONE and s.completed


def test_hold_timer_restarts_after_leaving_hold():
    s = at(Mode.HOLD, t=0.0)
    s = step(s, seen(1.5, ee_error=0.06))  # -> ALIGN
    s = step(s, seen(1.6, ee_error=0.01))  # -> HOLD again at 1.6
    assert s.mode is Mode.HOLD and s.hold_start == 1.6
    assert step(s, seen(2.1, ee_error=0.01)).mode is Mode.HOLD  # 2.1 s since first entry
    assert step(s, seen(1.6 + CFG.hold_duration, ee_error=0.01)).mode is Mode.DONE


@pytest.mark.parametrize(
    ("kw", "expected"),
    [
        ({"ee_error": 0.04}, Mode.DONE),
        ({"ee_error": 0.09}, Mode.DONE),  # disturbed, still DONE below done_exit_tol
        ({"ee_error": 0.11}, Mode.ALIGN),
        ({"ee_error": 0.01, "body_clearance": 0.01}, Mode.RECOVER),
        ({"ee_error": 0.01, "time_since_seen": 5.0}, Mode.RECOVER),
    ],
)
def test_done_guards(kw, expected):
    s = at(Mode.DONE, t=5.0, completed=True)
    out = step(s, seen(100.0, **kw))
    assert out.mode is expected
    assert out.completed  # the achievement is never forgotten


def test_done_stays_done_for_long():
    s = at(Mode.DONE, t=5.0, completed=True)
    assert step(s, seen(1e4, ee_error=0.02)) is s


# --- RECOVER ------------------------------------------------------------


def test_recover_waits_min_time_and_clearance():
    s = at(Mode.RECOVER, t=0.0)
    assert step(s, seen(CFG.recover_min_time - 0.01)).mode is Mode.RECOVER
    # Above min_body_clearance but inside the margin: not clear yet.
    close = seen(CFG.recover_min_time, body_clearance=CFG.min_body_clearance + 0.01)
    assert step(s, close).mode is Mode.RECOVER
    out = step(s, seen(CFG.recover_min_time))
    assert out.mode is Mode.APPROACH


def test_recover_without_target_goes_search():
    s = at(Mode.RECOVER, t=0.0)
    assert step(s, FSMInputs(t=0.5)).mode is Mode.RECOVER  # back off first
    assert step(s, FSMInputs(t=CFG.recover_min_time)).mode is Mode.SEARCH
    stale = seen(CFG.recover_min_time, time_since_seen=3.0)
    assert step(s, stale).mode is Mode.SEARCH


def test_recover_low_confidence_waits_then_times_out():
    s = at(Mode.RECOVER, t=0.0)
    doubtful = {"target_confidence": 0.2}
    assert step(s, seen(CFG.recover_min_time, **doubtful)).mode is Mode.RECOVER
    out = step(s, seen(CFG.recover_timeout, **doubtful))
    assert out.mode is Mode.SEARCH and "recover_timeout" in out.reason


def test_recover_timeout_even_when_not_clear():
    s = at(Mode.RECOVER, t=0.0)
    stuck = seen(CFG.recover_timeout, body_clearance=0.0)
    assert step(s, stuck).mode is Mode.SEARCH


def test_a_plan_expecting_the_plate_near_the_flower_starts_recover_and_holds_it():
    """``min_planned_ee_clearance``: the clearance the controller's plan predicts counts as too
    close below it (in every mode a flower is near), RECOVER waits while it stays below, and the
    default 0 ignores it, even a plan through the flower."""
    cfg = FSMConfig(min_planned_ee_clearance=0.015)
    for mode in (Mode.APPROACH, Mode.ALIGN, Mode.HOLD):
        out = step(at(mode), seen(0.1, ee_error=0.04, planned_ee_clearance=0.01), cfg)
        assert out.mode is Mode.RECOVER and "planned_ee_clearance" in out.reason, mode
        assert step(at(mode), seen(0.1, ee_error=0.04, planned_ee_clearance=0.02), cfg).mode is mode
        assert step(at(mode), seen(0.1, ee_error=0.04, planned_ee_clearance=-0.05)).mode is mode  # off
    recovering = at(Mode.RECOVER, t=0.0)
    assert step(recovering, seen(CFG.recover_min_time, planned_ee_clearance=0.01), cfg).mode is Mode.RECOVER
    assert step(recovering, seen(CFG.recover_min_time, planned_ee_clearance=0.015), cfg).mode is Mode.APPROACH
    with pytest.raises(FSMConfigError, match="min_planned_ee_clearance"):
        FSMConfig(min_planned_ee_clearance=-0.01)


# --- purity and validation -----------------------------------------------


def test_transition_is_pure():
    state = at(Mode.ALIGN, t=1.0)
    inputs = seen(2.0, ee_error=0.01)
    state_copy, inputs_copy = copy.deepcopy(state), copy.deepcopy(inputs)
    first = transition(state, inputs, CFG)
    second = transition(state, inputs, CFG)
    assert first == second and first.mode is Mode.HOLD
    assert state == state_copy and inputs == inputs_copy
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.mode = Mode.DONE  # type: ignore[misc]


def test_time_must_not_run_backwards():
    with pytest.raises(FSMInputError, match="t="):
        transition(at(Mode.ALIGN, t=5.0), seen(4.0), CFG)


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"min_confidence": 1.5}, "min_confidence"),
        ({"hold_tol": 0.0}, "hold_tol"),
        ({"hold_tol": 0.06, "hold_exit_tol": 0.05}, "hold_exit_tol"),
        ({"done_exit_tol": 0.04}, "done_exit_tol"),
        ({"align_recover_tol": 0.05}, "align_recover_tol"),
        ({"recover_min_time": 5.0, "recover_timeout": 2.0}, "recover_timeout"),
        ({"lost_timeout": -1.0}, "lost_timeout"),
        ({"v_tol": math.nan}, "v_tol"),
        ({"approach_tol": "0.1"}, "approach_tol"),
        ({"min_body_clearance": math.inf}, "min_body_clearance"),
    ],
)
def test_config_validation_names_the_parameter(kw, name):
    with pytest.raises(FSMConfigError, match=name) as err:
        FSMConfig(**kw)
    message = str(err.value)
    assert isinstance(err.value, ValueError) and isinstance(err.value, SkyGripError)
    assert f"FSMConfig.{name}={kw[name]!r}" in message
    assert any(word in message for word in ("allowed", "not a number", "NaN"))


def test_config_allows_disabled_timeouts():
    cfg = FSMConfig(search_timeout=math.inf, align_timeout=math.inf, recover_timeout=math.inf)
    assert step(at(Mode.ALIGN), seen(1e9), cfg).mode is Mode.ALIGN


@pytest.mark.parametrize(
    "kw",
    [
        {"t": math.nan},
        {"target_confidence": 1.2},
        {"ee_error": -0.1},
        {"uav_speed": math.nan},
        {"planned_ee_clearance": math.nan},
    ],
)
def test_inputs_validation(kw):
    with pytest.raises(FSMInputError, match=next(iter(kw))):
        FSMInputs(**{"t": 0.0, **kw})


def test_a_planned_clearance_may_be_behind_the_flower():
    assert FSMInputs(t=0.0, planned_ee_clearance=-0.2).planned_ee_clearance == -0.2


def test_mode_values_are_names():
    assert [m.value for m in Mode] == [
        "SEARCH",
        "APPROACH",
        "ALIGN",
        "HOLD",
        "DONE",
        "RECOVER",
    ]
    assert Mode.HOLD == "HOLD" and str(Mode.HOLD) == "HOLD" and Mode("DONE") is Mode.DONE


# --- FlowerFSM ---------------------------------------------------------


def _mission(fsm: FlowerFSM) -> list[Mode]:
    """A nominal mission at 50 Hz: acquire, approach, align, hold, done."""
    modes = []
    for k in range(400):
        t = 0.02 * k
        standoff = max(0.0, 1.0 - 0.5 * t)
        ee_error = max(0.01, 0.3 - 0.1 * max(0.0, t - 2.0))
        modes.append(
            fsm.step(
                seen(
                    t,
                    uav_to_standoff=standoff,
                    uav_speed=0.5 if standoff > 0.0 else 0.05,
                    ee_error=ee_error,
                )
            )
        )
    return modes


def test_mission_fsm_runs_a_nominal_mission_and_logs():
    fsm = FlowerFSM()
    modes = _mission(fsm)
    assert fsm.mode is Mode.DONE and fsm.mode.value == "DONE"
    assert [(e.from_mode, e.to_mode) for e in fsm.log] == [
        (Mode.SEARCH, Mode.APPROACH),
        (Mode.APPROACH, Mode.ALIGN),
        (Mode.ALIGN, Mode.HOLD),
        (Mode.HOLD, Mode.DONE),
    ]
    assert all(isinstance(e, Transition) and e.reason for e in fsm.log)
    times = [e.t for e in fsm.log]
    assert times == sorted(times)
    hold, done = fsm.log[2].t, fsm.log[3].t
    assert done - hold == pytest.approx(CFG.hold_duration, abs=0.021)
    assert modes.count(Mode.DONE) > 0


def test_mission_fsm_reset_is_deterministic():
    fsm = FlowerFSM()
    first = _mission(fsm)
    log = list(fsm.log)
    fsm.reset()
    assert fsm.mode is Mode.SEARCH and fsm.log == []
    assert _mission(fsm) == first and fsm.log == log


def test_mission_fsm_reset_to_mode():
    fsm = FlowerFSM(FSMConfig(hold_duration=0.5), t0=3.0)
    assert fsm.mode is Mode.SEARCH and fsm.state.entered_at == 3.0
    fsm.reset(t0=1.0, mode=Mode.ALIGN)
    assert fsm.step(seen(1.1, ee_error=0.01)) is Mode.HOLD
    assert fsm.step(seen(1.6, ee_error=0.01)) is Mode.DONE
    assert fsm.log[-1] == Transition(1.6, Mode.HOLD, Mode.DONE, "held for hold_duration")
