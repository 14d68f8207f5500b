"""The classical expert: perception -> mission FSM -> MPPI (UAV) + IK (arm).

It sees only the observation. In ``obs_mode="state"`` / ``"goal"`` the target
and the flower's facing normal are in it; in ``obs_mode="rgbd"`` they come from
:mod:`skygrip_agents.perception` (detection, depth association, fusion over time).

Per control step:

1. target ``p_t`` and normal ``n`` (observed or perceived);
2. the UAV standoff ``p_des = p_t - R_z(psi) p_arm(q_nom)`` with ``psi`` facing
   the flower (the paper's ``p_des = p_target + d_offset``);
3. the FSM picks the goal: a pre-standoff point ``approach_offset`` out along
   ``n`` while approaching, ``p_des`` while aligning and holding, a scan while
   searching and a back-off while recovering;
4. MPPI flies the UAV to the goal through the env's rates interface, with a
   disturbance observer feeding its model the estimated external force (wind);
5. the arm takes up the residual: IK of the target in the actual body frame,
   with an integrator on the joint error against servo droop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from skygrip_agents.fsm import FSMConfig, FSMInputs, MissionFSM, Mode
from skygrip_agents.ik import arm_correction
from skygrip_agents.mppi import MPPI, MPPISettings
from skygrip_agents.quad_model import QuadModel
from skygrip_env import robot_spec as spec
from skygrip_env.errors import ConfigError, check_range
from skygrip_env.tasks import HOVER_NORMAL, HOVER_TARGET, facing_yaw, standoff_uav_pos

_ARM_SCALE = spec.JOINT_RANGE[1]


@dataclass(frozen=True)
class ExpertSettings:
    """Settings of :class:`ExpertAgent` (SI units)."""

    mppi: MPPISettings = field(default_factory=MPPISettings)
    # ALIGN starts at the pre-standoff point, approach_offset (+ arm) away from the target.
    fsm: FSMConfig = field(default_factory=lambda: FSMConfig(align_recover_tol=0.6))
    free_space_target: bool = False  # Hover: no flower behind the target, no clearance checks
    # (position, normal) of a target known in advance (Hover's), used when the
    # observation holds none (obs_mode="rgbd"); None: perceive it.
    fixed_target: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    solve_every: int = 1  # MPPI solves every N steps; feedback / plan rows in between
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
    # Holds this far out along the normal from the target: gusts push the UAV (and the
    # end-effector, which the arm cannot move along body x) toward the flower.
    hold_backoff: float = 0.0  # m
    perception: str = "classical"

    def __post_init__(self) -> None:
        if not isinstance(self.solve_every, int) or self.solve_every < 1:
            raise ConfigError(f"solve_every={self.solve_every!r} must be an int >= 1")
        check_range("standoff", self.standoff, 0.0, 0.3)
        check_range("approach_offset", self.approach_offset, 0.0, 2.0)
        check_range("carrot_distance", self.carrot_distance, 0.05, 10.0)
        check_range("approach_speed", self.approach_speed, 0.01, 5.0)
        check_range("align_speed", self.align_speed, 0.01, 5.0)
        check_range("disturbance_gain", self.disturbance_gain, 0.0, 1.0)
        check_range("max_disturbance", self.max_disturbance, 0.0, 20.0)
        check_range("arm_integral_gain", self.arm_integral_gain, 0.0, 100.0)
        check_range("search_yaw_rate", self.search_yaw_rate, 0.0, 2.0)
        check_range("search_altitude", self.search_altitude, 0.3, 2.8)
        check_range("recover_backoff", self.recover_backoff, 0.0, 2.0)
        check_range("hold_backoff", self.hold_backoff, 0.0, 0.04)


@dataclass
class _Target:
    position: np.ndarray  # world, m
    normal: np.ndarray  # world, unit
    confidence: float = 1.0
    time_since_seen: float = 0.0


class ExpertAgent:
    """MPPI + FSM + IK expert for every SkyGrip env.

    Args:
        settings: :class:`ExpertSettings`.
        obs_mode: the env's ``obs_mode`` ("state", "goal" or "rgbd").
        action_mode: the env's ``action_mode`` (only "rates").
        control_dt: the env's agent period (s).
        image_size: (width, height) of the rgbd images, for perception.
    """

    OBS_MODES = ("state", "goal", "rgbd")
    ACTION_MODES = ("rates",)  # MPPI plans through the PX4-like rates interface

    def __init__(
        self,
        settings: ExpertSettings | None = None,
        obs_mode: str = "state",
        action_mode: str = "rates",
        control_dt: float = 0.02,
        image_size: tuple[int, int] = (160, 120),
    ) -> None:
        if obs_mode not in self.OBS_MODES:
            raise ConfigError(f"obs_mode={obs_mode!r} is not supported; choose one of {list(self.OBS_MODES)}")
        if action_mode not in self.ACTION_MODES:
            raise ConfigError(
                f"action_mode={action_mode!r} is not supported; choose one of {list(self.ACTION_MODES)}")
        self.settings = settings or ExpertSettings()
        self.obs_mode, self.action_mode = obs_mode, action_mode
        self.control_dt = float(control_dt)
        mppi_settings = self.settings.mppi
        if abs(mppi_settings.timestep - self.control_dt) > 1e-9:
            from dataclasses import replace

            mppi_settings = replace(mppi_settings, timestep=self.control_dt)
        self._mppi = MPPI(mppi_settings)
        self._model = QuadModel(self.control_dt)
        self._thrust_alpha = math.exp(-self.control_dt / spec.ROTOR_TIME_CONSTANT)
        self._fsm = MissionFSM(self.settings.fsm)
        self._perception = None
        if obs_mode == "rgbd":
            from skygrip_agents.perception import Perception

            self._perception = Perception(detector=self.settings.perception, image_size=image_size)
        self.reset()

    @classmethod
    def for_env(cls, env_id: str = "", obs_mode: str = "state", action_mode: str = "rates",
                control_dt: float = 0.02, image_size: tuple[int, int] = (160, 120),
                **overrides) -> ExpertAgent:
        """An expert with the settings for ``env_id`` (Hover's target has no flower behind it).

        ``overrides`` are :class:`ExpertSettings` fields, e.g. ``solve_every=3``.
        """
        import dataclasses

        valid = {f.name for f in dataclasses.fields(ExpertSettings)}
        unknown = sorted(set(overrides) - valid)
        if unknown:
            raise ConfigError(f"unknown ExpertSettings field {unknown[0]!r}; valid fields: {sorted(valid)}")
        task = {}
        if env_id.startswith("SkyGrip-Hover"):
            # Hover's target is a documented fixed point in free space: nothing to perceive,
            # no flower behind it.
            task = {"free_space_target": True, "fixed_target": (tuple(HOVER_TARGET), tuple(HOVER_NORMAL))}
        settings = ExpertSettings(**{**task, **overrides})
        return cls(settings, obs_mode, action_mode, control_dt, image_size)

    # ------------------------------------------------------------------ API
    def reset(self, seed: int | None = None) -> None:
        """Start a new episode."""
        self._mppi.reset(seed)
        self._mppi.external_force = np.zeros(3)  # no disturbance estimate carries over
        self._fsm.reset()
        if self._perception is not None:
            self._perception.reset()
        self._t = 0.0
        self._steps = 0
        self._force = np.zeros(3)
        self._thrust = spec.HOVER_THRUST  # N, collective thrust estimate (motor lag)
        self._last_x: np.ndarray | None = None
        self._last_u: np.ndarray | None = None
        self._arm_integral = np.zeros(2)
        self._search_yaw: float | None = None
        self._ref: np.ndarray | None = None
        self._target: _Target | None = None

    @property
    def fsm_state(self) -> str:
        """Current mission state (SEARCH, APPROACH, ALIGN, HOLD, DONE, RECOVER)."""
        return self._fsm.mode.value

    @property
    def target_estimate(self) -> np.ndarray | None:
        """World position (m) of the target the agent flies to, or None."""
        return None if self._target is None else self._target.position.copy()

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """stable-baselines3-compatible: returns (action, state).

        Takes one observation, or a batch of one as a VecEnv gives it (then the
        action has shape (1, 6)); the expert is stateful, so larger batches are refused.
        """
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
        first = observation["state" if "state" in observation else "observation"] \
            if isinstance(observation, dict) else observation
        if np.ndim(first) == 2:
            if np.shape(first)[0] != 1:
                raise ConfigError(f"predict() got a batch of {np.shape(first)[0]} observations; "
                                  "ExpertAgent is stateful: use one agent per env (batch of 1)")
            single = {k: np.asarray(v)[0] for k, v in observation.items()} \
                if isinstance(observation, dict) else np.asarray(observation)[0]
            return self.act(single)[None], state
        return self.act(observation), state

    def act(self, obs) -> np.ndarray:
        """Action (6,) float32 in [-1, 1] for observation ``obs``."""
        state = self._state_of(obs)
        p, quat, v, w = state[0:3], state[3:7], state[7:10], state[10:13]
        arm_q = state[13:15]
        x = np.concatenate([p, v, quat, w])
        self._update_disturbance(x)
        self._target = self._observe_target(obs, state)
        mode = self._step_fsm(p, v, state[17:20])
        goal_pos, goal_yaw = self._goal(mode, p, quat)
        ref_pos, ref_vel = self._reference(mode, p, goal_pos)
        u = self._uav_command(x, ref_pos, goal_yaw, ref_vel)
        q_des = self._arm_command(mode, p, quat, arm_q)
        self._last_x, self._last_u = x, u
        self._t += self.control_dt
        self._steps += 1
        action = np.concatenate([u, q_des / _ARM_SCALE])
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    # ------------------------------------------------------------------ parts
    def _state_of(self, obs) -> np.ndarray:
        if isinstance(obs, dict):
            key = "observation" if "observation" in obs else "state"
            return np.asarray(obs[key], dtype=float)
        return np.asarray(obs, dtype=float)

    def _observe_target(self, obs, state: np.ndarray) -> _Target | None:
        if self.obs_mode == "state":
            return _Target(state[17:20] + state[26:29], _unit(state[29:32]))
        if self.obs_mode == "goal":
            return _Target(np.asarray(obs["desired_goal"], dtype=float), _unit(state[26:29]))
        if self.settings.fixed_target is not None:
            position, normal = self.settings.fixed_target
            return _Target(np.asarray(position, dtype=float), _unit(normal))
        seen = self._perception.update(obs, self._t)
        if seen is None:
            return None
        normal = _unit(seen.normal)
        return _Target(seen.position + self.settings.standoff * normal, normal,
                       seen.confidence, seen.time_since_seen)

    def _update_disturbance(self, x: np.ndarray) -> None:
        """External-force observer: the model's velocity miss, low-pass filtered."""
        if self._last_x is None:
            return
        x_prev = np.append(self._last_x, self._thrust)
        thrust_cmd = spec.MAX_COLLECTIVE_THRUST * 0.5 * (self._last_u[0] + 1.0)
        self._thrust = thrust_cmd + self._thrust_alpha * (self._thrust - thrust_cmd)
        predicted = self._model.step(x_prev, self._last_u, self._force)
        miss = spec.TOTAL_MASS * (x[3:6] - predicted[3:6]) / self.control_dt
        s = self.settings
        self._force = self._force + s.disturbance_gain * miss
        norm = np.linalg.norm(self._force)
        if norm > s.max_disturbance:
            self._force *= s.max_disturbance / norm
        self._mppi.external_force = self._force

    def _step_fsm(self, p: np.ndarray, v: np.ndarray, ee: np.ndarray) -> Mode:
        target = self._target
        if target is None:
            inputs = FSMInputs(t=self._t, uav_speed=float(np.linalg.norm(v)))
        else:
            s = self.settings
            yaw = facing_yaw(target.normal)
            p_des = standoff_uav_pos(target.position, yaw)
            pre = p_des + s.approach_offset * target.normal
            flower_point = target.position - s.standoff * target.normal
            inputs = FSMInputs(
                t=self._t,
                target_known=True,
                target_confidence=target.confidence,
                time_since_seen=target.time_since_seen,
                ee_error=float(np.linalg.norm(ee - target.position)),
                uav_to_standoff=float(min(np.linalg.norm(p - pre), np.linalg.norm(p - p_des))),
                uav_speed=float(np.linalg.norm(v)),
                body_clearance=self._clearance(p, flower_point, target.normal),
                ee_clearance=self._clearance(ee, flower_point, target.normal),
            )
        return self._fsm.step(inputs)

    def _clearance(self, point: np.ndarray, flower_point: np.ndarray, normal: np.ndarray) -> float:
        """Distance (m) of ``point`` in front of the flower's disc plane (0 behind it)."""
        if self.settings.free_space_target:
            return math.inf
        return max(0.0, float(np.dot(point - flower_point, normal)))

    def _goal(self, mode: Mode, p: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, float]:
        s, target = self.settings, self._target
        yaw_now = _yaw(quat)
        if target is None or mode == Mode.SEARCH:
            if self._search_yaw is None:
                self._search_yaw = yaw_now
            self._search_yaw += s.search_yaw_rate * self.control_dt
            return np.array([p[0], p[1], s.search_altitude]), self._search_yaw
        self._search_yaw = None
        yaw = facing_yaw(target.normal)
        p_des = standoff_uav_pos(target.position, yaw)
        if mode == Mode.APPROACH:
            goal = p_des + s.approach_offset * target.normal
            # Arriving from the front: keep the pre-standoff point while still far.
            if np.linalg.norm(p - p_des) < s.approach_offset and np.dot(p - p_des, target.normal) > -0.02:
                goal = p_des
        elif mode == Mode.RECOVER:
            goal = p_des + s.recover_backoff * target.normal
        else:  # ALIGN, HOLD, DONE
            goal = p_des + s.hold_backoff * target.normal
        return goal, yaw

    def _reference(self, mode: Mode, p: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rate-limited reference toward ``goal``: position (m) and velocity (m/s), world.

        A goal that jumps (pre-standoff -> standoff) would make MPPI overshoot
        into the flower; the reference walks there at ``align_speed`` instead.
        """
        s = self.settings
        if self._ref is None:
            self._ref = p.copy()
        speed = s.approach_speed if mode in (Mode.APPROACH, Mode.SEARCH) else s.align_speed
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

    def _uav_command(self, x: np.ndarray, goal_pos: np.ndarray, goal_yaw: float,
                     goal_vel: np.ndarray) -> np.ndarray:
        if self._steps % self.settings.solve_every == 0:
            return self._mppi.command(x, goal_pos, goal_yaw, goal_vel)
        return self._mppi.feedback_command(x)

    def _arm_command(self, mode: Mode, p: np.ndarray, quat: np.ndarray, arm_q: np.ndarray) -> np.ndarray:
        target = self._target
        if target is None or mode not in (Mode.ALIGN, Mode.HOLD, Mode.DONE):
            self._arm_integral[:] = 0.0
            return np.zeros(2)
        q_des = arm_correction(target.position, p, quat, q_ref=arm_q)
        self._arm_integral += self.settings.arm_integral_gain * (q_des - arm_q) * self.control_dt
        self._arm_integral = np.clip(self._arm_integral, -0.2, 0.2)
        return np.clip(q_des + self._arm_integral, *spec.JOINT_RANGE)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / max(np.linalg.norm(v), 1e-9)


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


__all__ = ["ExpertAgent", "ExpertSettings"]
