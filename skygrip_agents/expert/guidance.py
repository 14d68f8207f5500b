"""Guidance: where the UAV should be for each mission mode, and a reference that walks there.

World frame z up, SI units. For a target ``p_t`` (the point the end-effector
must reach) facing along the unit normal ``n``:

* the *standoff* ``p_des = p_t - R_z(psi) p_arm(0)`` with ``psi`` facing the
  flower puts the end-effector on the target with the UAV level and the arm
  straight (:func:`skygrip_env.standoff_uav_pos`; the paper's
  ``p_des = p_target + d_offset``);
* the *pre-standoff* point ``p_des + approach_offset n`` is where APPROACH
  aims first, so the final approach runs straight in along ``-n``;
* the *flower point* ``p_t - standoff n`` is the flower's surface, from which
  the clearances of the UAV and of the end-effector are measured.

:class:`Guidance` turns the FSM's mode into a goal pose (a scan in SEARCH, a
back-off in RECOVER) and the goal into a rate-limited reference for MPPI; it
also measures the FSM's inputs from the same geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from skygrip_agents.expert.fsm import FSMInputs, Mode
from skygrip_agents.expert.settings import ExpertSettings
from skygrip_env import facing_yaw, quat_to_mat, standoff_uav_pos, wrap_angle, yaw_of_quat
from skygrip_env import robot_spec as spec

__all__ = ["ARM_HANG", "WEIGHT", "Guidance", "Standoff", "Target", "ee_above", "flower_surface", "push_toward"]

ARM_HANG = float(spec.arm_forward_kinematics(np.zeros(2))[2])  # m, EE below the body (< 0), arm straight
# Per step: the wind level rises within a few steps of a gust and decays over ~2 s, so the
# wind-dependent safety comes on at once and does not flicker between gusts.
_WIND_ATTACK, _WIND_DECAY = 0.3, 0.01
_MEAN_GAIN = 0.005  # per step: the slow mean of the disturbance estimate (~4 s at 50 Hz)


@dataclass
class Target:
    """The end-effector's target as the expert knows it (observed, fixed or perceived).

    Attributes:
        position: the point the end-effector must reach, world, m (``standoff`` in front of
            the flower's pollination point).
        normal: the flower's facing normal, world, unit.
        confidence: in [0, 1]; 1 for an observed or known target.
        time_since_seen: s since perception last saw it; 0 for an observed or known target.
    """

    position: np.ndarray
    normal: np.ndarray
    confidence: float = 1.0
    time_since_seen: float = 0.0


@dataclass(frozen=True)
class Standoff:
    """The standoff geometry of one target (see the module docstring); world frame, m, rad."""

    yaw: float  # rad, heading that faces the flower
    uav: np.ndarray  # p_des, m: UAV position that puts the end-effector on the target
    normal: np.ndarray  # unit, the target's facing normal

    @classmethod
    def of(cls, target: Target) -> Standoff:
        yaw = facing_yaw(target.normal)
        return cls(yaw, standoff_uav_pos(target.position, yaw), target.normal)

    def out(self, distance: float) -> np.ndarray:
        """The point ``distance`` (m) out from the standoff along the normal."""
        return self.uav + distance * self.normal

    def heading_error(self, quat: np.ndarray) -> float:
        """How far (rad, >= 0) the heading of attitude ``quat`` (wxyz) is from facing the flower."""
        return abs(wrap_angle(yaw_of_quat(quat) - self.yaw))


#: N, the vehicle's weight: a push F toward the flower takes a lean atan(F / WEIGHT) away from it.
WEIGHT = spec.TOTAL_MASS * spec.GRAVITY


def push_toward(force: np.ndarray, normal: np.ndarray) -> float:
    """The part (N, >= 0) of ``force`` (world) that pushes toward the flower facing ``normal``."""
    return max(0.0, -float(np.dot(force, normal)))


def flower_surface(target: Target, standoff: float) -> np.ndarray:
    """The flower's surface point (m, world) behind ``target``: ``standoff`` (m) in along its normal."""
    return target.position - standoff * target.normal


def ee_above(target: Target, p: np.ndarray) -> float:
    """Height (m) of the end-effector, the UAV at ``p`` with the arm straight, above ``target``."""
    return float(p[2] + ARM_HANG - target.position[2])


class Guidance:
    """Goal and reference for MPPI per FSM mode, and the FSM's measured inputs.

    Args:
        settings: the expert's settings (speeds, offsets, search altitude, ...).
        control_dt: time between calls, s.
    """

    def __init__(self, settings: ExpertSettings, control_dt: float) -> None:
        self.settings = settings
        self.control_dt = float(control_dt)
        tau = settings.wind_prior_time
        self._prior_keep = math.exp(-self.control_dt / tau) if tau > 0.0 else 0.0
        self.reset()

    def reset(self) -> None:
        """Start a new episode: no scan heading, the reference restarts at the UAV, no wind seen."""
        self._search_yaw: float | None = None  # rad, the scan's heading in SEARCH
        self._ref: np.ndarray | None = None  # m, world
        self._wind = 0.0  # N, low-passed magnitude of the disturbance estimate
        self._prior = self.settings.wind_prior  # N, the start's assumed wind, decaying (wind_prior_time)
        self._force = np.zeros(3)  # N, world: the latest disturbance estimate
        self._unwind = 0.0  # m, low-passed swing of the lean a gust away from the flower takes
        self._slow_force = np.zeros(3)  # N, world: the disturbance estimate's slow mean
        self._slow_samples = 0
        self._creep = False  # goal(): APPROACH's last leg at align_speed (not yet facing the flower)
        self._last_target: Target | None = None  # goal(): the flower last flown to, for SEARCH's start

    def restart(self) -> None:
        """A new target mid-episode: the reference restarts at the UAV; the wind level stays."""
        self._search_yaw = None
        self._ref = None
        self._last_target = None

    def restart_reference(self) -> None:
        """The next reference starts at the UAV (after a manoeuvre MPPI did not fly)."""
        self._ref = None

    def observe_disturbance(self, force: np.ndarray) -> None:
        """Take in the disturbance observer's estimate (N, world) for the wind-dependent standoff."""
        self._force = np.asarray(force, dtype=float).copy()
        self._prior *= self._prior_keep
        magnitude = float(np.linalg.norm(force))
        gain = _WIND_ATTACK if magnitude > self._wind else _WIND_DECAY
        self._wind += gain * (magnitude - self._wind)

    @property
    def wind_level(self) -> float:
        """Magnitude of the disturbance estimate, N: fast to rise, slow to decay."""
        return self._wind

    @property
    def hold_offset(self) -> float:
        """How far out along the normal (m) ALIGN and HOLD aim: ``hold_backoff`` plus the wind's
        share, plus ``unwind_backoff`` times the swing a push away from the flower's lean will
        unwind (:meth:`observe_unwind`), faded in with the wind level as the barriers are."""
        s = self.settings
        offset = min(s.hold_backoff + s.gust_backoff * self._wind, max(s.max_backoff, s.hold_backoff))
        if s.unwind_backoff > 0.0:
            offset += s.unwind_backoff * self._unwind * self.wind_fade
        return offset

    @property
    def wind_fade(self) -> float:
        """0 in calm air to 1 in wind: :attr:`wind_level` across ``barrier_wind`` (calm, strong N),
        the weight of MPPI's clearance barriers and of the unwind hold-out."""
        calm, strong = self.settings.barrier_wind
        level = max(self._wind, self._prior)
        return 1.0 if strong <= calm else min(max((level - calm) / (strong - calm), 0.0), 1.0)

    def observe_unwind(self, normal: np.ndarray) -> float:
        """Take in the swing (m) the end-effector may make toward the flower facing ``normal``
        when a gust pushing *away* from it dies: holding against a push takes a lean toward
        the flower, which swings the arm's tip (``ARM_HANG`` below the body) out by ``ARM_HANG``
        times the lean's sine; leveling brings it back in. The swing counted is that of the
        push now beyond the push of the disturbance estimate's slow mean (~4 s; a steady wind
        does not die).
        Low-passed fast to rise and slow to decay (as the wind level), so the hold stays out
        while the vehicle levels after the gust. Returns the low-passed swing."""
        self._slow_samples += 1  # a running mean at first, then exponential
        self._slow_force += max(_MEAN_GAIN, 1.0 / self._slow_samples) * (self._force - self._slow_force)

        def swing(force: np.ndarray) -> float:
            away = max(0.0, float(np.dot(force, normal)))
            return -ARM_HANG * away / math.hypot(away, WEIGHT)

        excess = max(0.0, swing(self._force) - swing(self._slow_force))
        gain = _WIND_ATTACK if excess > self._unwind else _WIND_DECAY
        self._unwind += gain * (excess - self._unwind)
        return self._unwind

    # ------------------------------------------------------------------ FSM inputs
    def surface(self, target: Target) -> np.ndarray:
        """The flower's surface point (m, world) behind ``target``: ``standoff`` in along its normal."""
        return flower_surface(target, self.settings.standoff)

    def fsm_inputs(self, t: float, target: Target | None, p: np.ndarray, v: np.ndarray,
                   ee: np.ndarray, quat: np.ndarray | None = None,
                   planned_ee_clearance: float = math.inf) -> FSMInputs:
        """The FSM's inputs at time ``t`` (s) from the UAV position ``p`` (m), velocity ``v``
        (m/s), end-effector position ``ee`` (m), world frame, attitude ``quat`` (wxyz; None:
        heading error 0) and the end-effector clearance (m) the controller's plan expects."""
        if target is None:
            return FSMInputs(t=t, uav_speed=float(np.linalg.norm(v)),
                             planned_ee_clearance=planned_ee_clearance)
        s = self.settings
        standoff = Standoff.of(target)
        pre = standoff.out(s.approach_offset)
        flower_point = self.surface(target)
        return FSMInputs(
            t=t,
            target_known=True,
            target_confidence=target.confidence,
            time_since_seen=target.time_since_seen,
            ee_error=float(np.linalg.norm(ee - target.position)),
            # Either the pre-standoff point or the standoff counts as arrived: a UAV that
            # starts in front of the flower goes to the standoff directly (see goal()).
            uav_to_standoff=float(min(np.linalg.norm(p - pre), np.linalg.norm(p - standoff.uav))),
            uav_speed=float(np.linalg.norm(v)),
            body_clearance=self._clearance(p, flower_point, target.normal),
            ee_clearance=max(0.0, self._clearance(ee, flower_point, target.normal)
                             - self.lean_swing(target.normal, quat)),
            planned_ee_clearance=planned_ee_clearance,
            heading_error=0.0 if quat is None else standoff.heading_error(quat),
        )

    def lean_swing(self, normal: np.ndarray, quat: np.ndarray | None) -> float:
        """How much nearer the flower (m) the end-effector will come as the vehicle leans into
        the disturbance estimate's push toward the flower, beyond the lean it has now.

        Holding against a push ``F`` toward the flower takes a lean ``atan(F / (m g))`` away
        from it, which swings the arm's tip, ``ARM_HANG`` below the body, toward the flower
        (0.5 cm per degree); the arm cannot move the end-effector along the body's x. The
        FSM sees the clearance less this swing times ``lean_lookahead``, so a gust that will
        take the end-effector into the flower starts RECOVER (a climb) before the lean does.
        0 with ``lean_lookahead`` 0, without an attitude, or for a free-space target.
        """
        s = self.settings
        if s.lean_lookahead == 0.0 or quat is None or s.free_space_target:
            return 0.0
        toward = push_toward(self._force, normal)
        if toward == 0.0:
            return 0.0
        sin_needed = toward / math.hypot(toward, WEIGHT)
        sin_now = float(np.dot(quat_to_mat(np.asarray(quat, dtype=float))[:, 2], normal))  # leaning away: > 0
        return -ARM_HANG * s.lean_lookahead * max(0.0, sin_needed - sin_now)

    def _clearance(self, point: np.ndarray, flower_point: np.ndarray, normal: np.ndarray) -> float:
        """Distance (m) of ``point`` in front of the flower's disc plane (0 behind it)."""
        if self.settings.free_space_target:
            return math.inf
        return max(0.0, float(np.dot(point - flower_point, normal)))

    # ------------------------------------------------------------------ goal
    def goal(self, mode: Mode, target: Target | None, p: np.ndarray,
             quat: np.ndarray) -> tuple[np.ndarray, float]:
        """Goal position (m, world) and heading (rad) for ``mode``, from the UAV's ``p`` and ``quat`` (wxyz).

        SEARCH (or no target): turn on the spot at ``search_yaw_rate`` at
        ``search_altitude``, but first, near the flower last flown to, RECOVER's back-off
        (:meth:`_backoff_left`). APPROACH: the pre-standoff point (the standoff once
        the UAV is in front of the flower and near it; :meth:`reference` walks that last
        leg at ``align_speed`` while the UAV does not yet face the flower). RECOVER: ``recover_climb`` up
        until the end-effector is above the target, then also ``recover_backoff`` out
        along the normal. ALIGN, HOLD, DONE: the standoff (:attr:`hold_offset` out).
        """
        s = self.settings
        self._creep = False
        if target is None or mode == Mode.SEARCH:
            backoff = self._backoff_left(p)
            if backoff is not None:
                return backoff
            if self._search_yaw is None:
                self._search_yaw = yaw_of_quat(quat)
            self._search_yaw += s.search_yaw_rate * self.control_dt
            return np.array([p[0], p[1], s.search_altitude]), self._search_yaw
        self._search_yaw = None
        if not s.free_space_target and mode != Mode.RECOVER:  # RECOVER's camera may be looking elsewhere
            self._last_target = target
        if s.unwind_backoff > 0.0 and not s.free_space_target:
            self.observe_unwind(target.normal)
        standoff = Standoff.of(target)
        p_des = standoff.uav
        if mode == Mode.APPROACH:
            goal = standoff.out(s.approach_offset)
            # Arriving from the front: keep the pre-standoff point while still far.
            if np.linalg.norm(p - p_des) < s.approach_offset and np.dot(p - p_des, target.normal) > -0.02:
                goal = p_des
                # The FSM starts ALIGN (and its align_speed) only facing the flower; a vehicle
                # still turning at the pre-standoff point would otherwise fly the last 30 cm at
                # approach_speed onto a target that a camera estimate may place 2 cm too deep.
                self._creep = standoff.heading_error(quat) >= s.fsm.align_heading_tol
        elif mode == Mode.RECOVER:
            goal = standoff.out(s.recover_backoff)
            if s.recover_climb > 0.0:
                # Up first, out once the end-effector (the body's height minus the arm's hang)
                # is half the climb above the target.
                goal = p_des if self.climbing(mode, target, p) else goal
                goal = goal + np.array([0.0, 0.0, s.recover_climb])
        else:  # ALIGN, HOLD, DONE
            goal = standoff.out(self.hold_offset)
        return goal, standoff.yaw

    def _backoff_left(self, p: np.ndarray) -> tuple[np.ndarray, float] | None:
        """RECOVER's back-off point and the heading facing the flower, while the UAV at ``p`` (m)
        is still within ``recover_backoff`` + 0.2 m (horizontally: at any height above it) of the
        standoff of the flower it last flew to outside RECOVER, and not yet ``recover_backoff``
        less 5 cm out from it; else None (and the flower is forgotten). A search that starts
        there (the target lost in RECOVER: the camera, on the arm, does not see the flower from
        above it) would otherwise sink to ``search_altitude`` in front of the head, or turn the
        end-effector across it, with no barrier on (the plate can sink onto the head's top petals)."""
        last = self._last_target
        if last is None:
            return None
        s = self.settings
        standoff = Standoff.of(last)
        out = float(np.dot(p - standoff.uav, last.normal))
        away = float(np.linalg.norm((p - standoff.uav)[:2]))
        if out >= s.recover_backoff - 0.05 or away > s.recover_backoff + 0.2:
            self._last_target = None
            return None
        return standoff.out(s.recover_backoff) + np.array([0.0, 0.0, s.recover_climb]), standoff.yaw

    def climb_left(self, mode: Mode, target: Target | None, p: np.ndarray) -> float:
        """How far (m) RECOVER's end-effector still is below ``recover_climb`` above the target
        (0 outside RECOVER, without a target or a climb, or once there). Always up: going down
        would bring the body's propellers onto the head's upper petals."""
        climb = self.settings.recover_climb
        if mode != Mode.RECOVER or target is None or climb <= 0.0:
            return 0.0
        return max(0.0, climb - ee_above(target, p))

    def climbing(self, mode: Mode, target: Target | None, p: np.ndarray) -> bool:
        """Whether RECOVER is in its climb: the end-effector not yet half ``recover_climb``
        above the target (then RECOVER also backs off)."""
        return self.climb_left(mode, target, p) > 0.5 * self.settings.recover_climb

    # ------------------------------------------------------------------ reference
    def reference(self, mode: Mode, p: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rate-limited reference toward ``goal``: position (m) and velocity (m/s), world.

        A goal that jumps (pre-standoff -> standoff) would make MPPI overshoot
        into the flower; the reference walks there at ``align_speed`` instead
        (``approach_speed`` in APPROACH and SEARCH, but ``align_speed`` on APPROACH's
        last leg while the vehicle does not yet face the flower, see :meth:`goal`), at most
        ``carrot_distance`` ahead of the UAV.
        """
        s = self.settings
        if self._ref is None:
            self._ref = p.copy()
        fast = mode in (Mode.APPROACH, Mode.SEARCH) and not self._creep
        speed = s.approach_speed if fast else s.align_speed
        step = goal - self._ref
        dist = float(np.linalg.norm(step))
        max_step = speed * self.control_dt
        if dist > max_step:
            step *= max_step / dist
            vel = step / self.control_dt
        else:
            vel = np.zeros(3)
        self._ref = self._ref + step
        lag = self._ref - p
        if np.linalg.norm(lag) > s.carrot_distance:  # the UAV fell behind: pull the reference back
            self._ref = p + lag * (s.carrot_distance / np.linalg.norm(lag))
        return self._ref.copy(), vel
