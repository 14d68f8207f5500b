"""A flower-safety shield any rates-mode agent can wear: the expert's clearance check and RECOVER's climb.

:class:`ShieldedAgent` wraps an agent (a learned policy, a user's own) and passes its actions
through unless the internal model predicts that the end-effector plate would reach the
flower. Per control step (world frame z up, SI units):

1. the state, the disturbance (wind, mass or rotor loss) estimate and the command delay
   estimate are updated from the observation, as the expert does
   (:class:`~skygrip_agents.control.DisturbanceObserver`, :class:`~skygrip_agents.control.CommandDelay`);
2. the target and the flower's facing normal: observed (``obs_mode="state"`` / ``"goal"``)
   or, from the camera alone (``"rgbd"``), :mod:`skygrip_agents.perception`'s estimate, taken
   ``camera_margin`` nearer than seen as the expert takes it;
3. the inner agent acts (every step, so its own state stays in step with the episode);
4. while the end-effector is near the flower, the internal model
   (:class:`~skygrip_agents.control.QuadModel`) is rolled forward from where the commands in
   flight take it (by the delay estimate, and at least ``assumed_delay``: an unseen latency is
   the shield's worst case): one step under the inner agent's own command, then ``horizon`` seconds of
   the back-up manoeuvre (RECOVER's level climb,
   :meth:`~skygrip_agents.expert.recover.RecoverReflex.climb_command`, leaning away against the
   push and the motion toward the flower). Along that path the vehicle's parts (the plate's
   corners, the arm, the body and the four rotors, each with its radius) must stay outside
   the flower's keep-out box (:func:`keepout_clearance`: behind the plane ``margin`` in front
   of the seed disc, within the largest head's radius of the pollination point across the
   normal, below the head's top: head and stem) at the arm's present and commanded poses;
   a path that comes within ``margin`` of it now, or ``margin_rate`` more per second further
   ahead (the model's error grows along the path), refuses the inner command;
5. refused, the shield flies the back-up itself (the climb, the arm held where it was: the
   expert's swing aside assumes a vehicle facing the flower, which another agent need not
   fly); it hands control back once the inner command passes the check with twice the margin.

So an agent that pushes straight at the flower is stopped and lifted clear; one that never
comes near it is never overridden. ``override_steps`` counts the steps the shield flew in
the episode (:class:`~skygrip_agents.common.ReportsOverrides`; the evaluation runner reports
it per episode). The check is the back-up's: the inner command passes if the back-up flown
after it stays clear, so from any state the shield lets the inner agent reach, its own
back-up (as the model predicts it) still does. Only the rates interface is modelled: other
action modes are refused.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from skygrip_agents.common.agent import Agent, ReportsMode, ReportsTarget, SB3Predict
from skygrip_agents.common.settings import Settings, real, setting
from skygrip_agents.control import CommandDelay, DisturbanceObserver, QuadModel
from skygrip_agents.expert.guidance import Target, flower_surface
from skygrip_agents.expert.recover import RecoverReflex
from skygrip_agents.expert.settings import ExpertSettings
from skygrip_agents.perception import Perception
from skygrip_env import ConfigError, check_choice, quat_to_mat, state_layout
from skygrip_env import robot_spec as spec

__all__ = ["ShieldSettings", "ShieldedAgent", "keepout_clearance"]

HEAD_RADIUS_MAX = 0.15  # m, the largest flower head (the env's documented range)

_ARM_SCALE = spec.JOINT_RANGE[1]  # arm actions are joint setpoints over the joint limit
# m: the shield checks while the end-effector is within this of the target (the largest head,
# the vehicle's reach from the end-effector to the rotors and what 0.4 s at 1 m/s covers)
_NEAR = 0.9


@dataclass(frozen=True)
class ShieldSettings(Settings):
    """The shield's figures (see the module docstring)."""

    margin: float = setting(0.005, real(0.0, 0.1), "m, the least clearance the back-up path may come to now")
    margin_rate: float = setting(0.025, real(0.0, 1.0), "m/s, the margin grows this much per second ahead (the "
                                                        "model's error grows along the path)")
    horizon: float = setting(0.4, real(0.02, 2.0), "s, how long the back-up is rolled out in the check")
    brake_gain: float = setting(0.0, real(0.0, 20.0), "1/s, the back-up leans against motion toward the "
                                                      "flower as against a push of mass x this x speed")
    assumed_delay: float = setting(0.06, real(0.0, 0.2), "s, the check takes the commands sent this long ago "
                                                          "as still in flight until the delay estimate says more")
    climb: float = setting(0.25, real(0.05, 1.0), "m, the back-up climbs the end-effector this far above the "
                                                  "target before the inner agent flies again")


class ShieldedAgent(SB3Predict):
    """``inner`` with the flower-safety shield (see the module docstring).

    Args:
        inner: the agent to shield (:class:`~skygrip_agents.common.Agent`), flying the env's rates interface.
        expert: the expert's settings for the env (:func:`~skygrip_agents.expert.settings_for_env`: its
            standoff, the climb reflex, the estimators, perception); default ``ExpertSettings()``.
        obs_mode: the env's ``obs_mode`` ("state", "goal" or "rgbd").
        action_mode: the env's ``action_mode`` (only "rates").
        control_dt: the env's agent period (s).
        image_size: (width, height) of the rgbd images, px.
        settings: :class:`ShieldSettings`.
    """

    OBS_MODES = ("state", "goal", "rgbd")
    ACTION_MODES = ("rates",)

    def __init__(self, inner: Agent, expert: ExpertSettings | None = None, obs_mode: str = "state",
                 action_mode: str = "rates",
                 control_dt: float = 0.02, image_size: tuple[int, int] = (160, 120),
                 settings: ShieldSettings | None = None) -> None:
        check_choice("obs_mode", obs_mode, self.OBS_MODES)
        if action_mode not in self.ACTION_MODES:
            raise ConfigError(f"action_mode={action_mode!r}: the shield models the rates interface only; "
                              "use an agent of an env with action_mode='rates'")
        if not isinstance(inner, Agent):
            raise ConfigError(f"inner={type(inner).__name__} is not an agent (reset(seed), act(obs))")
        self.inner = inner
        self.settings = settings or ShieldSettings()
        self.obs_mode, self.control_dt = obs_mode, float(control_dt)
        self._expert = expert or ExpertSettings()
        self._layout = state_layout(obs_mode)
        e = self._expert
        self._observer = DisturbanceObserver(self.control_dt, e.disturbance_gain, e.max_disturbance)
        self._delay = CommandDelay(self.control_dt, e.max_delay)
        self._model = QuadModel(self.control_dt)
        self._reflex = RecoverReflex(dataclasses.replace(e, escape_accel=max(e.escape_accel, 1.0)))
        self._perception = Perception(detector=e.perception, image_size=image_size) if obs_mode == "rgbd" \
            else None
        self.reset()

    # ------------------------------------------------------------------ API
    def reset(self, seed: int | None = None) -> None:
        """A new episode: the inner agent's, the estimates' and the override count's."""
        self.inner.reset(seed)
        self._observer.reset()
        self._delay.reset()
        self._reflex.reset()
        if self._perception is not None:
            self._perception.reset()
        self._t = 0.0
        self._target: Target | None = None
        self._engaged = False
        self._held_arm: np.ndarray | None = None
        self.override_steps = 0
        self.steps = 0
        self.least_predicted_clearance = math.inf  # m, over the episode's checks

    @property
    def overriding(self) -> bool:
        """Whether the shield flew the last step."""
        return self._engaged

    @property
    def fsm_state(self) -> str:
        """``"SHIELD"`` while the shield flies, else the inner agent's mode (or ``"INNER"``)."""
        if self._engaged:
            return "SHIELD"
        return self.inner.fsm_state if isinstance(self.inner, ReportsMode) else "INNER"

    @property
    def target_estimate(self) -> np.ndarray | None:
        """The inner agent's target estimate where it has one, else the shield's own."""
        if isinstance(self.inner, ReportsTarget):
            return self.inner.target_estimate
        return None if self._target is None else self._target.position.copy()

    def act(self, obs) -> np.ndarray:
        """The inner agent's action for ``obs``, or the back-up's where the check refuses it."""
        layout, s = self._layout, self.settings
        state = np.asarray(obs["observation" if "observation" in obs else "state"] if isinstance(obs, dict)
                           else obs, dtype=float)
        p, quat, v = state[layout.uav_pos], state[layout.uav_quat], state[layout.uav_vel]
        x = np.concatenate([p, v, quat, state[layout.uav_rate]])
        thrust = self._observer.thrust
        force = self._observer.update(x)
        self._delay.update(x, thrust, force)
        self._target = self._observe_target(obs, state)
        action = np.asarray(self.inner.act(obs), dtype=np.float32).reshape(6)
        ee, arm_q = state[layout.ee_pos], state[layout.arm_q]
        target = self._target
        engaged = False
        if self._watching(target, ee):
            start = self._plan_start(x, thrust, force)
            q_cmd = np.asarray(action[4:6], dtype=float) * _ARM_SCALE
            clearance = min(self._backup_clearance(start, action[0:4], target, force, q) for q in (arm_q, q_cmd))
            self.least_predicted_clearance = min(self.least_predicted_clearance, clearance)
            engaged = clearance < (2.0 if self._engaged else 1.0) * s.margin  # hands back with a hysteresis
        self._engaged = engaged
        if not engaged:
            self._held_arm = None
        else:
            u = self._reflex.climb_command(start, self._climb_left(target, ee), target, ee,
                                           self._braking_force(start, target, force))
            if self._held_arm is None:  # the arm holds the pose the check assumed (no swing: the
                self._held_arm = arm_q.copy()  # inner agent need not face the flower as the expert does)
            action = np.clip(np.concatenate([u, self._held_arm / _ARM_SCALE]), -1.0, 1.0).astype(np.float32)
            self.override_steps += 1
        self._delay.record(np.asarray(action[0:4], dtype=float))
        applied = self._delay.applied()
        self._observer.record(x, np.asarray(action[0:4], dtype=float) if applied is None else applied)
        self._t += self.control_dt
        self.steps += 1
        return action

    # ------------------------------------------------------------------ parts
    def _observe_target(self, obs, state: np.ndarray) -> Target | None:
        layout, e = self._layout, self._expert
        if e.free_space_target:
            return None  # no flower behind the target (Hover): nothing to keep clear of
        if self.obs_mode == "state":
            return Target(state[layout.ee_pos] + state[layout.target_rel], _unit(state[layout.target_normal]))
        if self.obs_mode == "goal":
            return Target(np.asarray(obs["desired_goal"], dtype=float), _unit(state[layout.target_normal]))
        seen = self._perception.update(obs, self._t)
        if seen is None:
            return self._target  # the last estimate, while there was one
        normal = _unit(seen.normal)
        return Target(seen.position + (e.standoff + e.camera_margin) * normal, normal)

    def _climb_left(self, target: Target, ee: np.ndarray) -> float:
        """How far (m) the end-effector still is below ``climb`` above the target."""
        return max(0.0, self.settings.climb - float(ee[2] - target.position[2]))

    def _watching(self, target: Target | None, ee: np.ndarray) -> bool:
        """Whether a flower is near enough to check: the end-effector within ``_NEAR`` of the target."""
        return target is not None and float(np.linalg.norm(ee - target.position)) < _NEAR

    def _plan_start(self, x: np.ndarray, thrust: float, force: np.ndarray) -> np.ndarray:
        """Model state (14,) where the commands in flight take the vehicle (thrust last)."""
        assumed = int(round(self.settings.assumed_delay / self.control_dt))
        start = self._delay.predict(x, thrust, force, max(self._delay.delay, assumed))
        return start if start.shape[0] == 14 else np.append(start, thrust)

    def _braking_force(self, x: np.ndarray, target: Target, force: np.ndarray) -> np.ndarray:
        """The push the back-up leans against: the disturbance estimate plus mass x ``brake_gain`` x the
        horizontal speed toward the flower (as if the motion were a push toward it)."""
        toward = float(np.dot(x[3:6], target.normal))
        if toward >= 0.0:
            return force
        brake = spec.TOTAL_MASS * self.settings.brake_gain * toward * target.normal
        brake[2] = 0.0
        return force + brake

    def _backup_clearance(self, start: np.ndarray, u: np.ndarray, target: Target, force: np.ndarray,
                          arm_q: np.ndarray) -> float:
        """Least plate clearance (m) in front of the flower's plane along one step of ``u`` then
        ``horizon`` of the back-up, the arm at ``arm_q``, from ``start`` (see the module docstring)."""
        steps = max(1, int(round(self.settings.horizon / self.control_dt)))
        offset = spec.arm_forward_kinematics(arm_q)
        traj = np.empty((steps + 2, 14))
        traj[0] = start
        xk = self._model.step(start, np.asarray(u, dtype=float), force)
        traj[1] = xk
        for k in range(steps):
            ee = xk[0:3] + quat_to_mat(xk[6:10]) @ offset
            u_backup = self._reflex.climb_command(xk, self._climb_left(target, ee), target, ee,
                                                  self._braking_force(xk, target, force))
            xk = self._model.step(xk, u_backup, force)
            traj[k + 2] = xk
        gaps = keepout_clearance(traj, flower_surface(target, self._expert.standoff), target.normal, arm_q)
        return float(np.min(gaps - self.settings.margin_rate * self.control_dt * np.arange(gaps.shape[0])))


#: The vehicle's parts the check keeps out of the flower: body-frame points (the body's centre,
#: the four rotors) and their radii (m); the arm's and the plate's follow the arm's pose.
_BODY_POINTS = np.vstack([np.zeros(3), spec.ROTOR_POSITIONS])
_BODY_RADII = np.array([max(spec.BODY_HALF_SIZE)] + [spec.ROTOR_RADIUS] * 4)
_ARM_RADIUS = 0.02  # m, about the links' and servos' half width
_BEHIND = 0.4  # m, the box's depth behind the disc (the head and the stem's top)


def keepout_clearance(traj: np.ndarray, point: np.ndarray, normal: np.ndarray, arm_q: np.ndarray) -> np.ndarray:
    """Least clearance (m; negative: inside) of the vehicle's parts to a flower's keep-out box at each
    row (T,) of ``traj`` (T, >= 10) of model states ``[p, v, q wxyz, ...]``, the arm at ``arm_q`` (rad).

    The box: in front to the plane through the pollination ``point`` facing ``normal`` (world),
    ``_BEHIND`` back from it, ``HEAD_RADIUS_MAX`` across the normal either side and up from the
    point (the largest head), and down to the floor (the stem). A part at ``x`` with radius
    ``r`` clears it by ``max(n.(x - c) - r, |lateral| - R - r, up - R - r, -(n.(x - c)) - _BEHIND - r)``.
    """
    n = np.asarray(normal, dtype=float)
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    c = np.asarray(point, dtype=float)
    offset = spec.arm_forward_kinematics(arm_q)
    tip = spec.rot_x(float(arm_q[0] + arm_q[1]))
    y, z = tip[:, 1] * spec.PLATE_HALF_SIZE[1], tip[:, 2] * spec.PLATE_HALF_SIZE[2]
    body = np.vstack([_BODY_POINTS, 0.5 * offset, offset + y + z, offset + y - z, offset - y + z, offset - y - z])
    radii = np.concatenate([_BODY_RADII, [_ARM_RADIUS, 0.0, 0.0, 0.0, 0.0]])
    q = traj[:, 6:10] / np.linalg.norm(traj[:, 6:10], axis=1, keepdims=True)
    w, qx, qy, qz = q.T
    rot = np.stack([
        np.stack([1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - w * qz), 2 * (qx * qz + w * qy)], -1),
        np.stack([2 * (qx * qy + w * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - w * qx)], -1),
        np.stack([2 * (qx * qz - w * qy), 2 * (qy * qz + w * qx), 1 - 2 * (qx * qx + qy * qy)], -1),
    ], -2)  # (T, 3, 3)
    world = traj[:, None, 0:3] + np.einsum("tij,kj->tki", rot, body) - c  # (T, K, 3) from the point
    out = world @ n
    across = world - out[..., None] * n
    up = across[..., 2]
    lateral = np.linalg.norm(across - up[..., None] * np.array([0.0, 0.0, 1.0]), axis=-1)
    head = HEAD_RADIUS_MAX
    gap = np.maximum.reduce([out - radii, lateral - head - radii, up - head - radii, -out - _BEHIND - radii])
    return gap.min(axis=1)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / max(float(np.linalg.norm(v)), 1e-9)
