"""The mission expert: pollinate every flower of SkyGrip-Pollinate-v0, one after another.

The paper's mission FSM ends in *continue the mission*; this layer does that on
top of the one-flower :class:`~skygrip_agents.ExpertAgent`:

    TRANSIT    fly a route (:mod:`~skygrip_agents.mission.route`: the farm's lanes, or over the
               top) to the next flower's pre-standoff point, arm at rest
    POLLINATE  the one-flower expert (FSM, MPPI, IK) on that flower until it is done
    SCAN       (rgbd only) patrol the aisles facing the benches while no flower that is
               known and not yet visited remains; flowers seen are added to a map
    FINISHED   every flower done: hold position

``obs_mode="state"``: the flowers, their normals and done flags come from the
observation's slots; the next flower is the nearest by route length.
``obs_mode="rgbd"``: the flowers are found by perception (the same detector and
tracker as the one-flower expert), kept in a map of known flowers with a visited
mark; a flower counts as done when the one-flower FSM completes its hold. Closed
green buds are not detected, so they are never targets (the routes and the
approach keep clear of them as of any flower).
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from skygrip_agents.common.agent import SB3Predict
from skygrip_agents.expert import ExpertAgent, ExpertSettings, Standoff, Target, settings_for_env
from skygrip_agents.mission.patrol import patrol_legs
from skygrip_agents.mission.route import LAYOUTS, RouteFollower, plan_route, route_length
from skygrip_agents.mission.settings import MissionSettings
from skygrip_agents.perception import Perception
from skygrip_env import ConfigError, check_choice, check_int, mission_layout, state_layout, wrap_angle, yaw_of_quat
from skygrip_env import farm_layout as farm

__all__ = ["KnownFlower", "MissionExpert", "MissionPhase"]

_SLOTS = mission_layout("state")  # the state observation: the one-flower state, then the flowers' slots
_TASK = _SLOTS.task


class MissionPhase(str, enum.Enum):
    TRANSIT = "TRANSIT"
    POLLINATE = "POLLINATE"
    SCAN = "SCAN"
    FINISHED = "FINISHED"

    def __str__(self) -> str:
        return self.value


@dataclasses.dataclass
class KnownFlower:
    """A flower in the mission's map (world, m): its target (``standoff`` in front of the
    pollination point) and facing normal; ``done`` once pollinated, ``tries`` started."""

    target: np.ndarray
    normal: np.ndarray
    done: bool = False
    tries: int = 0
    track_id: int | None = None


class MissionExpert(SB3Predict):
    """Classical expert for SkyGrip-Pollinate-v0 (``obs_mode`` "state" or "rgbd", rates actions).

    Args:
        num_flowers: the mission's target count (the env's ``num_flowers``); the rgbd
            expert stops searching once it has done this many.
        layout: the env's ``layout`` ("farm" or "random").
        settings: the one-flower expert's settings (default: Approach's).
        mission: :class:`MissionSettings`.
        obs_mode, control_dt, image_size: as for :class:`~skygrip_agents.ExpertAgent`.
    """

    OBS_MODES = ("state", "rgbd")

    def __init__(self, num_flowers: int = 4, layout: str = "farm", settings: ExpertSettings | None = None,
                 mission: MissionSettings | None = None, obs_mode: str = "state", control_dt: float = 0.02,
                 image_size: tuple[int, int] = (160, 120)) -> None:
        check_choice("obs_mode", obs_mode, self.OBS_MODES)
        self.layout = check_choice("layout", layout, LAYOUTS)
        self.num_flowers = check_int("num_flowers", num_flowers, 1, 8)
        self.mission = mission or MissionSettings()
        if not isinstance(self.mission, MissionSettings):
            raise ConfigError(f"mission={mission!r} must be a MissionSettings")
        self.obs_mode = obs_mode
        self.control_dt = float(control_dt)
        self.expert = ExpertAgent(settings or settings_for_env("SkyGrip-Approach-v0"), obs_mode, "rates",
                                  control_dt, image_size)
        self._layout = state_layout(obs_mode)
        self._perception = Perception(detector=self.expert.settings.perception, image_size=image_size,
                                      lock_target=False) if obs_mode == "rgbd" else None
        self.reset()

    @classmethod
    def for_env(cls, env, **overrides) -> MissionExpert:
        """A mission expert for a SkyGrip-Pollinate-v0 env instance (reads its arguments)."""
        raw = env.unwrapped
        return cls(num_flowers=raw.num_flowers, layout=raw.layout, obs_mode=raw.obs_mode,
                   control_dt=raw.control_dt, image_size=raw.image_size, **overrides)

    # ------------------------------------------------------------------ API
    def reset(self, seed: int | None = None) -> None:
        self.expert.reset(seed)
        if self._perception is not None:
            self._perception.reset()
        self.flowers: list[KnownFlower] = []
        self.phase = MissionPhase.TRANSIT
        self._current: int | None = None
        self._route: RouteFollower | None = None
        self._route_yaw = 0.0
        self._started = 0.0
        self._t = 0.0
        self._patrol_index = 0
        self._sweeping = False
        self._swept: float | None = None
        self._hold_point: np.ndarray | None = None
        self._yaw_ref: float | None = None  # rad, the rate-limited heading reference
        self._yaw = 0.0
        self._patrol = patrol_legs(self.mission.scan_altitude) if self.obs_mode == "rgbd" else []
        self.log: list[tuple[float, str, int | None]] = []  # (t, phase, flower index)

    @property
    def fsm_state(self) -> str:
        """The mission phase, with the one-flower FSM's mode while pollinating."""
        if self.phase is MissionPhase.POLLINATE:
            return f"POLLINATE/{self.expert.fsm_state}"
        return self.phase.value

    @property
    def done_count(self) -> int:
        return sum(f.done for f in self.flowers)

    def act(self, obs) -> np.ndarray:
        state = np.asarray(obs["state"] if isinstance(obs, dict) else obs, dtype=float)
        p = state[self._layout.uav_pos]
        self._yaw = yaw_of_quat(state[self._layout.uav_quat])
        if self._yaw_ref is None:
            self._yaw_ref = self._yaw
        self._update_map(obs, state)
        action = self._step(obs, state, p)
        self._t += self.control_dt
        return action

    # ------------------------------------------------------------------ map
    def _update_map(self, obs, state: np.ndarray) -> None:
        if self.obs_mode == "state":
            ee = state[_TASK.ee_pos]
            slots = _SLOTS.slots(state)
            valid = slots[:, _SLOTS.valid] > 0.5
            if not self.flowers:
                self.flowers = [KnownFlower(ee + s[_SLOTS.target_rel], _unit(s[_SLOTS.target_normal]))
                                for s in slots[valid]]
            for flower, s in zip(self.flowers, slots[valid], strict=True):
                flower.target = ee + s[_SLOTS.target_rel]
                flower.done = flower.done or bool(s[_SLOTS.done] > 0.5)
            return
        self._perception.update(obs, self._t)
        # The target stands `standoff` in front of the seen flower, taken `camera_margin` nearer
        # (ExpertSettings: the camera's mounting is known only to about a centimetre).
        standoff = self.expert.settings.standoff + self.expert.settings.camera_margin
        for track in self._perception.tracker.tracks:
            if track.hits < self.mission.min_hits or track.confidence < self.mission.min_confidence:
                continue
            if not self._plausible(track.position, track.normal):
                continue
            target = track.position + standoff * track.normal
            known = next((f for f in self.flowers if f.track_id == track.track_id), None)
            if known is None:
                near = [f for f in self.flowers
                        if np.linalg.norm(f.target - target) < self.mission.merge_distance]
                known = near[0] if near else None
            if known is None:
                self.flowers.append(KnownFlower(target, track.normal.copy(), track_id=track.track_id))
            elif not known.done:
                known.target, known.normal, known.track_id = target, track.normal.copy(), track.track_id

    def _plausible(self, point: np.ndarray, normal: np.ndarray) -> bool:
        """Whether a perceived flower (pollination point, normal) can be one of this farm's.

        Farm: it faces an aisle and stands at one of the layout's slots (within
        ``max_slot_error``); random: it faces level. Oblique views of overlapping heads
        and depth from a head in front of another give ghosts that fail this.
        """
        n = _unit(normal)
        if self.layout == "farm":
            return (abs(float(n[1])) >= math.cos(self.mission.max_normal_error)
                    and farm.slot_error(point, n) <= self.mission.max_slot_error)
        return abs(float(n[2])) <= math.sin(self.mission.max_normal_error)

    # ------------------------------------------------------------------ phases
    def _step(self, obs, state: np.ndarray, p: np.ndarray) -> np.ndarray:
        if self.phase is MissionPhase.POLLINATE:
            flower = self.flowers[self._current]
            finished = flower.done if self.obs_mode == "state" else self.expert.completed
            timed_out = self._t - self._started > self.mission.flower_timeout
            if not (finished or timed_out):
                return self.expert.act(self._one_flower_obs(obs, state, flower), target=self._target(flower))
            flower.done = flower.done or finished
            self._leave(p, flower)
        self._note_sweep(p)
        if self._route is None or (self.phase is MissionPhase.SCAN and any(not f.done for f in self.flowers)):
            self._choose(p)  # at the start, or a flower turned up while patrolling
        if self.phase is MissionPhase.FINISHED:
            return self.expert.fly(obs, self._hold_point, np.zeros(3), self._heading())
        ref, vel = self._route.reference(p)
        arrived = self._route.finished and np.linalg.norm(ref - p) < 0.15
        if arrived and self._heading_error() < self.mission.yaw_tol:
            if self.phase is MissionPhase.TRANSIT and self._current is not None:
                self._begin_pollinating()
                flower = self.flowers[self._current]
                return self.expert.act(self._one_flower_obs(obs, state, flower), target=self._target(flower))
            if self.phase is MissionPhase.TRANSIT:
                self._choose(p)  # backed out of a flower: what next
            else:
                self._advance_patrol(p)
            if self.phase is MissionPhase.FINISHED:
                return self.expert.fly(obs, self._hold_point, np.zeros(3), self._heading())
            ref, vel = self._route.reference(p)
        return self.expert.fly(obs, ref, vel, self._heading())

    def _heading(self) -> float:
        """The heading reference: toward the route's heading at ``yaw_rate`` at most (rad)."""
        step = wrap_angle(self._route_yaw - self._yaw_ref)
        limit = self.mission.yaw_rate * self.control_dt
        self._yaw_ref = wrap_angle(self._yaw_ref + min(max(step, -limit), limit))
        return self._yaw_ref

    def _heading_error(self) -> float:
        return abs(wrap_angle(self._route_yaw - self._yaw))

    def _one_flower_obs(self, obs, state: np.ndarray, flower: KnownFlower):
        if self.obs_mode == "rgbd":
            return obs
        one = state[:_SLOTS.slots_start].copy()
        one[_TASK.target_rel] = flower.target - state[_TASK.ee_pos]
        one[_TASK.target_normal] = flower.normal
        return one

    def _target(self, flower: KnownFlower) -> Target:
        return Target(flower.target.copy(), _unit(flower.normal))

    def _begin_pollinating(self) -> None:
        self.phase = MissionPhase.POLLINATE
        self._started = self._t
        self.flowers[self._current].tries += 1
        self.expert.next_target()
        self.log.append((self._t, self.phase.value, self._current))

    def _leave(self, p: np.ndarray, flower: KnownFlower) -> None:
        """Back straight out along the flower's normal, then choose what comes next."""
        out = Standoff.of(self._target(flower)).out(self.expert.settings.approach_offset)
        self._current = None
        self._yaw_ref = self._yaw  # the one-flower expert had the heading
        self._route = RouteFollower(p, [out], self.mission.cruise_speed * 0.5, self.control_dt)
        self._route_yaw = Standoff.of(self._target(flower)).yaw
        self.phase = MissionPhase.TRANSIT
        self._hold_point = out
        self.log.append((self._t, "LEAVE", None))

    def _next_open(self, p: np.ndarray) -> int | None:
        """Index of the nearest (by route) known flower not done, fewest tries first."""
        best, best_key = None, None
        for i, flower in enumerate(self.flowers):
            if flower.done:
                continue
            goal = self._approach_point(flower)
            length = route_length(p, plan_route(p, goal, self.layout, self.mission.cruise_altitude))
            key = (flower.tries, length)
            if best_key is None or key < best_key:
                best, best_key = i, key
        return best

    def _approach_point(self, flower: KnownFlower) -> np.ndarray:
        return Standoff.of(self._target(flower)).out(self.expert.settings.approach_offset)

    def _choose(self, p: np.ndarray) -> None:
        """After a flower (or at the start): the next flower's route, a patrol leg, or the end."""
        if self.done_count >= self.num_flowers or (self.obs_mode == "state" and self.flowers
                                                   and all(f.done for f in self.flowers)):
            self.phase = MissionPhase.FINISHED
            self._hold_point = p.copy() if self._hold_point is None else self._hold_point
            self.log.append((self._t, self.phase.value, None))
            return
        nxt = self._next_open(p)
        if nxt is None:
            self._start_patrol_leg(p)
            return
        flower = self.flowers[nxt]
        goal = self._approach_point(flower)
        self._current = nxt
        self._route = RouteFollower(p, plan_route(p, goal, self.layout, self.mission.cruise_altitude),
                                    self.mission.cruise_speed, self.control_dt)
        self._route_yaw = Standoff.of(self._target(flower)).yaw
        self.phase = MissionPhase.TRANSIT
        self.log.append((self._t, self.phase.value, nxt))

    # ------------------------------------------------------------------ patrol (rgbd)
    def _start_patrol_leg(self, p: np.ndarray) -> None:
        """Fly (at cruise speed) to where the current patrol leg's sweep resumes."""
        if not self._patrol:
            raise ConfigError("no flower left to do and no patrol: the state observation lists every flower")
        a, b, yaw = self._patrol[self._patrol_index % len(self._patrol)]
        # Resume the sweep where it stopped (a flower interrupted it), not at its start.
        resume = a.copy()
        if self._swept is not None:
            resume[0] = self._swept
        self._current = None
        self._sweeping = False
        self._route = RouteFollower(p, plan_route(p, resume, self.layout, self.mission.cruise_altitude),
                                    self.mission.cruise_speed, self.control_dt)
        self._route_yaw = yaw
        self.phase = MissionPhase.SCAN

    def _advance_patrol(self, p: np.ndarray) -> None:
        """A patrol route ended: sweep the leg, or go on to the next leg."""
        a, b, yaw = self._patrol[self._patrol_index % len(self._patrol)]
        if not self._sweeping:
            self._sweeping = True
            self._route = RouteFollower(p, [b], self.mission.scan_speed, self.control_dt)
            return
        self._patrol_index += 1
        self._swept = None
        self._start_patrol_leg(p)

    def _note_sweep(self, p: np.ndarray) -> None:
        """Remember how far the current sweep got (x, m) so that it resumes there."""
        if self.phase is MissionPhase.SCAN and self._sweeping:
            self._swept = float(p[0])


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / max(float(np.linalg.norm(v)), 1e-9)
