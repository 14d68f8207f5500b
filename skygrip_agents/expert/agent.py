"""The classical expert: perception -> the one-flower FSM -> MPPI (UAV) + IK (arm).

It sees only the observation. In ``obs_mode="state"`` / ``"goal"`` the target
and the flower's facing normal are in it; in ``obs_mode="rgbd"`` they come from
:mod:`skygrip_agents.perception` (detection, depth association, fusion over time).

Per control step (world frame z up, SI units):

1. the target ``p_t`` and normal ``n``: observed, known in advance
   (``ExpertSettings.fixed_target``) or perceived;
2. the FSM (:mod:`~skygrip_agents.expert.fsm`) advances on inputs measured from the
   standoff geometry (:mod:`~skygrip_agents.expert.guidance`) and on where MPPI's last plan
   takes the end-effector plate (:meth:`~skygrip_agents.control.MPPI.plan_clearance`);
3. guidance picks the goal for the mode (pre-standoff point, standoff, scan,
   back-off) and a rate-limited reference toward it;
4. MPPI (:class:`~skygrip_agents.control.MPPI`) flies the UAV to the reference through the
   env's rates interface, its model fed the external force (wind) estimated by
   the disturbance observer (:mod:`~skygrip_agents.control.disturbance`);
5. the arm (:mod:`~skygrip_agents.expert.arm`) takes up the residual: IK of the target
   from the actual pose, with an integrator against servo droop; in RECOVER's climb
   near the flower's face it swings aside (``ExpertSettings.escape_swing``); the climb itself
   is a reflex outside MPPI (:mod:`~skygrip_agents.expert.recover`).

It satisfies :class:`~skygrip_agents.common.Agent` (and reports ``fsm_state`` and
``target_estimate``); ``predict`` is the shared SB3-style adapter. Settings and the
per-task presets are in :mod:`~skygrip_agents.expert.settings`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from skygrip_agents.common.agent import SB3Predict
from skygrip_agents.control import MPPI, CommandDelay, DisturbanceObserver
from skygrip_agents.expert.arm import ArmController
from skygrip_agents.expert.fsm import FlowerFSM, Mode
from skygrip_agents.expert.guidance import Guidance, Target, ee_above
from skygrip_agents.expert.recover import CLIMB_DONE, RecoverReflex
from skygrip_agents.expert.settings import ExpertSettings, settings_for_env
from skygrip_agents.perception import Perception
from skygrip_env import ConfigError, check_choice, state_layout
from skygrip_env import robot_spec as spec

__all__ = ["ExpertAgent"]

# Arm actions are joint setpoints normalized by the joint limit (the env's rates-mode a[4:6]).
_ARM_SCALE = spec.JOINT_RANGE[1]
# m: an end-effector this far above its target is above any flower head (radius <= 0.15 m,
# the env's documented range) by the plate's half side and a margin.
_ABOVE_ANY_HEAD = 0.20


class ExpertAgent(SB3Predict):
    """MPPI + FSM + IK expert for every SkyGrip env.

    Args:
        settings: :class:`~skygrip_agents.expert.ExpertSettings`; default ``ExpertSettings()``.
        obs_mode: the env's ``obs_mode`` ("state", "goal" or "rgbd").
        action_mode: the env's ``action_mode`` (only "rates").
        control_dt: the env's agent period (s).
        image_size: (width, height) of the rgbd images, px, for perception.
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
        check_choice("obs_mode", obs_mode, self.OBS_MODES)
        check_choice("action_mode", action_mode, self.ACTION_MODES)
        self.settings = settings or ExpertSettings()
        self.obs_mode, self.action_mode = obs_mode, action_mode
        self.control_dt = float(control_dt)
        self._layout = state_layout(obs_mode)
        s = self.settings
        mppi_settings = s.mppi
        if abs(mppi_settings.timestep - self.control_dt) > 1e-9:  # MPPI's model steps at the agent period
            mppi_settings = dataclasses.replace(mppi_settings, timestep=self.control_dt)
        self._mppi = MPPI(mppi_settings)
        self._observer = DisturbanceObserver(self.control_dt, s.disturbance_gain, s.max_disturbance)
        self._delay = CommandDelay(self.control_dt, s.max_delay)
        self._fsm = FlowerFSM(s.fsm)
        self._guidance = Guidance(s, self.control_dt)
        self._arm = ArmController(s.arm_integral_gain, self.control_dt)
        self._reflex = RecoverReflex(s)
        self._perception = Perception(detector=s.perception, image_size=image_size) if obs_mode == "rgbd" \
            else None
        self.reset()

    @classmethod
    def for_env(cls, env_id: str = "", obs_mode: str = "state", action_mode: str = "rates",
                control_dt: float = 0.02, image_size: tuple[int, int] = (160, 120),
                **overrides) -> ExpertAgent:
        """An expert with the settings for ``env_id`` (:func:`~skygrip_agents.expert.settings.settings_for_env`).

        ``overrides`` are :class:`ExpertSettings` fields, e.g. ``solve_every=3``;
        unknown names raise :class:`~skygrip_env.ConfigError` naming them.
        """
        return cls(settings_for_env(env_id, **overrides), obs_mode, action_mode, control_dt, image_size)

    # ------------------------------------------------------------------ API
    def reset(self, seed: int | None = None) -> None:
        """Start a new episode (``seed`` reseeds MPPI's sampling noise)."""
        self._mppi.reset(seed)
        self._mppi.external_force = np.zeros(3)  # no disturbance estimate carries over
        self._observer.reset()
        self._delay.reset()
        self._fsm.reset()
        self._guidance.reset()
        self._arm.reset()
        if self._perception is not None:
            self._perception.reset()
        self._t = 0.0  # s since the episode began
        self._planned_clearance = np.inf  # m, the plate's least clearance along MPPI's last plan
        self._reflex.reset()
        self._steps = 0
        self._target: Target | None = None

    @property
    def fsm_state(self) -> str:
        """Current mission state (SEARCH, APPROACH, ALIGN, HOLD, DONE, RECOVER)."""
        return self._fsm.mode.value

    @property
    def target_estimate(self) -> np.ndarray | None:
        """World position (m) of the target the agent flies the end-effector to, or None."""
        return None if self._target is None else self._target.position.copy()

    def act(self, obs, target: Target | None = None) -> np.ndarray:
        """Action (6,) float32 in [-1, 1] for observation ``obs``.

        ``target`` (a :class:`~skygrip_agents.expert.guidance.Target`) overrides the target the
        observation or perception gives: a mission planner picks the flower this way.
        """
        layout = self._layout
        state = self._state_of(obs)
        p, quat, v = state[layout.uav_pos], state[layout.uav_quat], state[layout.uav_vel]
        arm_q, ee = state[layout.arm_q], state[layout.ee_pos]
        x = self._observe_motion(state)
        self._target = self._observe_target(obs, state) if target is None else target
        mode = self._fsm.step(self._guidance.fsm_inputs(self._t, self._target, p, v, ee, quat,
                                                        self._planned_clearance))
        face = self._set_barrier(mode, p, arm_q)
        goal_pos, goal_yaw = self._guidance.goal(mode, self._target, p, quat)
        ref_pos, ref_vel = self._guidance.reference(mode, p, goal_pos)
        plan_from = self._delay.predict(x, self._observer.thrust, self._mppi.external_force)
        # m, RECOVER's climb left while it flies it as a reflex
        climb = self._guidance.climb_left(mode, self._target, p) if self.settings.escape_accel > 0.0 else 0.0
        if climb > CLIMB_DONE:
            self._guidance.restart_reference()  # MPPI's reference starts where the climb leaves it
        u = self._uav_command(x, plan_from, ref_pos, goal_yaw, ref_vel, climb, ee)
        # The next step's FSM reads where this plan takes the plate (FSMConfig.min_planned_ee_clearance).
        self._planned_clearance = np.inf if face is None else \
            self._mppi.plan_clearance(self._target.normal, face, self.settings.planned_clearance_time)
        # The arm's setpoint, too, lands `delay` steps late: aim it from the pose the body will have.
        q_des = self._arm.command(mode, self._target, plan_from[0:3], plan_from[6:10], arm_q)
        if climb > CLIMB_DONE:
            q_des = self._reflex.swing(q_des, ee, quat, self._target)
        else:
            self._reflex.release()
        self._t += self.control_dt
        self._steps += 1
        action = np.concatenate([u, q_des / _ARM_SCALE])
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def fly(self, obs, ref_pos: np.ndarray, ref_vel: np.ndarray, yaw: float) -> np.ndarray:
        """Action that flies the UAV along a reference (transit between flowers), arm at rest.

        ``ref_pos`` (m) and ``ref_vel`` (m/s) are world-frame, ``yaw`` in rad; the FSM
        does not advance and no clearance barrier is set (the planner keeps the route clear).
        """
        x = self._observe_motion(self._state_of(obs))
        self._mppi.clear_barrier()
        self._planned_clearance = np.inf
        plan_from = self._delay.predict(x, self._observer.thrust, self._mppi.external_force)
        ref_pos, ref_vel = np.asarray(ref_pos, float), np.asarray(ref_vel, float)
        u = self._uav_command(x, plan_from, ref_pos, float(yaw), ref_vel)
        self._t += self.control_dt
        self._steps += 1
        action = np.concatenate([u, np.zeros(2)])
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def next_target(self) -> None:
        """Start over on a new flower mid-episode: the FSM, the reference, the arm and the
        perception restart; the disturbance estimate and MPPI's plan carry on."""
        self._fsm.reset(self._t)
        self._guidance.restart()
        self._arm.reset()
        if self._perception is not None:
            self._perception.reset()
        self._target = None
        self._planned_clearance = np.inf
        self._reflex.release()

    @property
    def command_delay(self) -> int:
        """The estimated command delay, agent steps (0 until there is evidence of one)."""
        return self._delay.delay

    @property
    def completed(self) -> bool:
        """Whether the FSM has reached DONE (held the target) since the last target began."""
        return bool(self._fsm.state.completed)

    def _observe_motion(self, state: np.ndarray) -> np.ndarray:
        """MPPI's model state from the observation, with the disturbance and delay estimates updated."""
        layout = self._layout
        p, quat = state[layout.uav_pos], state[layout.uav_quat]
        v, w = state[layout.uav_vel], state[layout.uav_rate]
        x = np.concatenate([p, v, quat, w])  # MPPI's model state (quad_model's order)
        thrust = self._observer.thrust  # during the last step (before this update advances it)
        self._mppi.external_force = self._observer.update(x)
        self._delay.update(x, thrust, self._mppi.external_force)
        self._guidance.observe_disturbance(self._mppi.external_force)
        return x

    def _uav_command(self, x: np.ndarray, plan_from: np.ndarray, ref_pos: np.ndarray, yaw: float,
                     ref_vel: np.ndarray, climb: float = 0.0, ee: np.ndarray | None = None) -> np.ndarray:
        """MPPI's rates command planned from ``plan_from``: the measured state ``x``, or where the
        commands in flight will take the vehicle once a command delay has been estimated
        (:meth:`~skygrip_agents.control.CommandDelay.predict`). ``climb`` (m) > 1 cm: RECOVER's
        climb (:meth:`~skygrip_agents.expert.recover.RecoverReflex.climb_command`) instead; MPPI
        still plans, so its plan stays warm."""
        if self._steps % self.settings.solve_every == 0:
            u = self._mppi.command(plan_from, ref_pos, yaw, ref_vel)
        else:
            u = self._mppi.feedback_command(plan_from)
        if climb > CLIMB_DONE:
            u = self._reflex.climb_command(plan_from, climb, self._target, ee, self._mppi.external_force)
            self._mppi.applied(u)  # its thrust estimate and smoothness cost follow what is flown
        self._delay.record(u)
        applied = self._delay.applied()  # what acts during this step: sent `delay` steps ago
        self._observer.record(x, u if applied is None else applied)
        return u

    def applied(self, action: np.ndarray) -> None:
        """The action the env actually got after the last :meth:`act`, when another policy flew
        the step (DAgger: the expert labels the learner's states). Its disturbance observer and
        MPPI's thrust estimate then follow what was flown, not what the expert proposed."""
        action = np.asarray(action, dtype=float)
        if action.shape != (6,):
            raise ConfigError(f"applied: action of shape {action.shape}, expected (6,)")
        self._delay.replace_last(action[:4])
        applied = self._delay.applied()
        self._observer.replace_command(action[:4] if applied is None else applied)
        self._mppi.applied(action[:4])

    # ------------------------------------------------------------------ parts
    def _set_barrier(self, mode, p: np.ndarray, arm_q: np.ndarray) -> np.ndarray | None:
        """MPPI learns the end-effector's place (the arm's pose now) and the flower's plane.

        The barriers keep the end-effector plate and the body off that plane, with
        weights that grow with the disturbance estimate (``barrier_wind``): only with a
        real flower (not Hover's free-space point), outside SEARCH, and while the UAV is
        in front of the flower (behind it the plane means nothing). Returns a point of the
        plane (m, world) where it applies, else None.
        """
        target, face = self._target, None
        if target is not None and not self.settings.free_space_target and mode != Mode.SEARCH:
            surface = self._guidance.surface(target)
            # Above the largest head (RECOVER's climb) the plane is no obstacle: MPPI may back off.
            if float(np.dot(p - surface, target.normal)) > 0.0 and ee_above(target, p) <= _ABOVE_ANY_HEAD:
                face = surface
        if face is None:
            self._mppi.clear_barrier()
            return None
        tip = spec.rot_x(float(arm_q[0] + arm_q[1]))  # the plate's axes in the body frame
        axes = np.stack((tip[:, 1] * spec.PLATE_HALF_SIZE[1], tip[:, 2] * spec.PLATE_HALF_SIZE[2]))
        self._mppi.set_end_effector(spec.arm_forward_kinematics(arm_q), axes)
        scale = self._guidance.wind_fade
        if scale == 0.0:  # the same plan as a zero-weight barrier, without computing it in every rollout
            self._mppi.clear_barrier()
        else:
            self._mppi.set_barrier(target.normal, face, scale)
        return face

    def _state_of(self, obs) -> np.ndarray:
        if isinstance(obs, dict):
            key = "observation" if "observation" in obs else "state"
            return np.asarray(obs[key], dtype=float)
        return np.asarray(obs, dtype=float)

    def _observe_target(self, obs, state: np.ndarray) -> Target | None:
        """The target this step: from the observation, the settings, or perception (world, m)."""
        layout = self._layout
        if self.obs_mode == "state":
            # target_rel is relative to the end-effector.
            return Target(state[layout.ee_pos] + state[layout.target_rel], _unit(state[layout.target_normal]))
        if self.obs_mode == "goal":
            return Target(np.asarray(obs["desired_goal"], dtype=float), _unit(state[layout.target_normal]))
        if self.settings.fixed_target is not None:
            position, normal = self.settings.fixed_target
            return Target(np.asarray(position, dtype=float), _unit(normal))
        seen = self._perception.update(obs, self._t)
        if seen is None:
            return None
        # Perception gives the pollination point; the target stands `standoff` in front of it,
        # from a flower taken `camera_margin` nearer than seen (the mounting's uncertainty).
        normal = _unit(seen.normal)
        s = self.settings
        return Target(seen.position + (s.standoff + s.camera_margin) * normal, normal,
                      seen.confidence, seen.time_since_seen)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / max(np.linalg.norm(v), 1e-9)
