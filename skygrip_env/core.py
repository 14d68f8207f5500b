"""The core SkyGrip environment shared by every task.

A task subclass only says where the vehicle starts and where the target is
(:meth:`SkyGripEnv._sample_episode`); this class owns the model, the PX4-like
flight stack, wind, sensing, rewards, termination and rendering.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import mujoco  # after skygrip_env/__init__ chose MUJOCO_GL
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from skygrip_env import config, scene
from skygrip_env import robot_spec as spec
from skygrip_env.actuation import FlightStack
from skygrip_env.camera import DepthCamera
from skygrip_env.config import ACTION_MODES, OBS_MODES, RENDER_MODES  # noqa: F401  (re-exported)
from skygrip_env.episode import EpisodeStart, FlowerPose
from skygrip_env.errors import ActionError, check_range
from skygrip_env.fault_randomization import check_randomize_faults
from skygrip_env.faults import FaultRandomization, Faults, FaultSettings
from skygrip_env.geometry import head_clearance, yaw_of_quat
from skygrip_env.observation import ACTION_DIM, StateObserver, state_bounds
from skygrip_env.rendering import Renderer
from skygrip_env.scene_control import SceneControl
from skygrip_env.step_reward import StepReward
from skygrip_env.termination import ContactClassifier, recover_from_divergence, termination_reason
from skygrip_env.wind import Wind, drag_force


class SkyGripEnv(StepReward, SceneControl, FaultRandomization, gym.Env, EzPickle):
    """Base class; see the task classes (Hover, Approach, Align) for the documentation."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    #: Task defaults for the arguments whose signature default is ``None`` (see :mod:`config`).
    task_defaults: dict[str, Any] = config.TASK_DEFAULTS

    def __init__(
        self,
        obs_mode: str = "state",
        action_mode: str = "rates",
        reward_type: str = "dense",
        render_mode: str | None = None,
        physics_rate: float = 500.0,
        control_rate: float = 50.0,
        image_width: int = 160,
        image_height: int = 120,
        render_width: int = 320,
        render_height: int = 240,
        render_shadows: bool = False,
        num_flowers: int = 1,
        standoff: float = 0.04,
        success_threshold: float = 0.05,
        hold_time: float | None = None,
        terminate_on_success: bool = True,
        start_spread: float = 1.0,
        clearance_reward: float = 0.0,
        facing_reward: float = 0.0,
        approach_reward: float = 0.0,
        closing_reward: float = 0.0,
        wind_speed: float | None = None,
        gust_std: float | None = None,
        gust_time_constant: float = 1.0,
        state_noise_std: float = 0.0,
        depth_noise_std: float | None = None,
        depth_missing_prob: float | None = None,
        rotor_efficiency: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0),
        rotor_fault_time: float = 0.0,
        action_latency: float = 0.0,
        mass_scale: float = 1.0,
        camera_blackout: float = 0.0,
        camera_pose_error: tuple[float, float] = (0.0, 0.0),
        image_noise_std: float = 0.0,
        randomize_faults: bool | dict[str, Any] = False,
        **unknown: Any,
    ) -> None:
        config.check_unknown(unknown)
        args = dict(locals())
        for key in ("self", "unknown", "__class__"):
            args.pop(key, None)
        EzPickle.__init__(self, **args)
        args = config.resolve(args, self.task_defaults)
        self.obs_mode, self.action_mode, self.reward_type = obs_mode, action_mode, reward_type
        self.render_mode = render_mode
        self.image_size = (int(image_width), int(image_height))
        self.render_size = (int(render_width), int(render_height))
        self.render_shadows = bool(render_shadows)
        self.num_flowers = int(num_flowers)
        self.standoff = float(standoff)
        self.success_threshold = float(success_threshold)
        self.hold_time = float(args["hold_time"])
        self.terminate_on_success = bool(terminate_on_success)
        self.start_spread = float(start_spread)
        self.clearance_reward = float(clearance_reward)
        self.facing_reward = float(facing_reward)
        self.approach_reward = float(approach_reward)
        self.closing_reward = float(closing_reward)
        self.state_noise_std = float(state_noise_std)
        self.depth_noise_std = float(args["depth_noise_std"])
        self.depth_missing_prob = float(args["depth_missing_prob"])
        self.physics_dt = 1.0 / float(physics_rate)
        self.n_substeps = int(round(float(physics_rate) / float(control_rate)))
        self.control_dt = self.physics_dt * self.n_substeps
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.control_dt))}
        self.wind_speed, self.gust_std = float(args["wind_speed"]), float(args["gust_std"])
        self.gust_time_constant = float(gust_time_constant)
        self._wind = Wind(self.wind_speed, self.gust_std, self.gust_time_constant)

        self.faults = FaultSettings(
            tuple(float(v) for v in rotor_efficiency), float(rotor_fault_time), float(action_latency),
            float(mass_scale), float(camera_blackout), tuple(float(v) for v in camera_pose_error),
            float(image_noise_std))
        self._fault_distribution = check_randomize_faults("randomize_faults", randomize_faults)
        self._build_model()
        self._build_spaces()
        self._camera = DepthCamera(self.model, self.image_size, self.depth_noise_std, self.depth_missing_prob)
        self._view_renderer: Renderer | None = None
        self._prev_action = np.zeros(ACTION_DIM)
        self._episode: EpisodeStart | None = None
        self._flowers: list[FlowerPose] = []
        # (front-face centre, normal, radius) per flower head, for info["ee_clearance"].
        self._head_fronts: list = [((0.0, 0.0, -100.0), (1.0, 0.0, 0.0), 0.0)] * self._scene_flowers()
        if obs_mode == "goal":
            # Only here: SB3 treats any env with compute_reward as goal-conditioned.
            self.compute_reward = self._compute_reward

    # ------------------------------------------------------------------ setup
    def _build_model(self) -> None:
        width = max(self.image_size[0], self.render_size[0])
        height = max(self.image_size[1], self.render_size[1])
        options = self._scene_options(width, height)
        xml, assets = scene.build_model_xml(options)
        self.model = mujoco.MjModel.from_xml_string(xml, assets)
        self.model.opt.timestep = self.physics_dt
        self.data = mujoco.MjData(self.model)
        m = self.model
        # The airframe body (welded to the free attachment frame, which has no mass).
        self._body_id = m.body("quadrotor/uav").id
        self._ee_site = m.site("quadrotor/ee").id
        self._arm_qadr = [m.jnt_qposadr[m.joint(f"quadrotor/arm_joint{j}").id] for j in (1, 2)]
        self._arm_dadr = [m.jnt_dofadr[m.joint(f"quadrotor/arm_joint{j}").id] for j in (1, 2)]
        self._contacts = ContactClassifier(m)
        self._flower_handles = [scene.FlowerHandles(m, i) for i in range(self._scene_flowers())]
        self._flight = FlightStack(m, self.data, self.action_mode, self.physics_dt, self.n_substeps,
                                   self._body_id)
        self._faults = Faults(self.faults, m, self._flight.rotor_ids, self._body_id, "quadrotor/arm_camera",
                              self.control_dt) if self.faults.any or self._fault_distribution else None
        self._observer = StateObserver(m, self.obs_mode, self._arm_qadr, self._arm_dadr, self.state_noise_std)

    def _build_spaces(self) -> None:
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        low, high = state_bounds(self.obs_mode)
        state_space = spaces.Box(low, high, dtype=np.float32)
        width, height = self.image_size
        if self.obs_mode == "state":
            self.observation_space = state_space
        elif self.obs_mode == "rgbd":
            self.observation_space = spaces.Dict({
                "state": state_space,
                "rgb": spaces.Box(0, 255, (height, width, 3), dtype=np.uint8),
                "depth": spaces.Box(0.0, spec.CAMERA_FAR, (height, width, 1), dtype=np.float32),
            })
        else:
            goal = spaces.Box(-10.0, 10.0, (3,), dtype=np.float32)
            self.observation_space = spaces.Dict(
                {"observation": state_space, "achieved_goal": goal, "desired_goal": goal})

    def set_start_spread(self, start_spread: float) -> None:
        """Set ``start_spread`` (0-1) for the following resets: a curriculum's handle.

        Through wrappers and vector envs: ``env.get_wrapper_attr("set_start_spread")(s)``,
        ``vec_env.env_method("set_start_spread", s)``. Raises ConfigError outside 0-1.
        """
        self.start_spread = float(check_range("start_spread", start_spread, 0.0, 1.0))

    # ------------------------------------------------------------------ task hooks
    def _sample_episode(self, rng: np.random.Generator) -> EpisodeStart:
        raise NotImplementedError

    def _scene_flowers(self) -> int:
        """How many flower models the scene compiles (targets and distractors)."""
        return self.num_flowers

    def _scene_options(self, width: int, height: int) -> scene.SceneOptions:
        return scene.SceneOptions(self._scene_flowers(), width, height)

    def _advance_success(self, info: dict[str, Any], reason: str | None) -> bool:
        """Advance the hold on this step's ``info``; True on the step the episode succeeds.

        Sets ``info["hold_time"]``, ``info["is_success"]`` and ``info["success_held"]``.
        """
        within = info["within_tolerance"]
        self._hold = self._hold + self.control_dt if within else 0.0
        # The hold completes on a step within tolerance (hold_time=0 succeeds on the first one).
        just_succeeded = within and not self._succeeded and self._hold >= self.hold_time - 1e-9
        self._succeeded = (self._succeeded or just_succeeded) and reason is None  # a failure undoes it
        info["hold_time"] = self._hold
        info["is_success"] = info["success_held"] = self._succeeded
        return just_succeeded

    # ------------------------------------------------------------------ flowers
    def _place_flower(self, i: int, pose: FlowerPose) -> None:
        """Move flower ``i``'s mocap bodies and shrink its geoms to ``pose``."""
        front = np.asarray(pose.disc_center, dtype=float) + scene.DISC_FRONT * pose.normal
        self._head_fronts[i] = (tuple(front.tolist()), tuple(pose.normal.tolist()), float(pose.head_radius))
        self._flower_handles[i].place(self.model, self.data, pose)

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        episode = self._sample_episode(self.np_random)
        self._episode = episode
        self._flowers = list(episode.flowers)
        for i, pose in enumerate(episode.flowers):
            self._place_flower(i, pose)
        d.qpos[0:3] = episode.uav_pos
        d.qpos[3:7] = episode.uav_quat / np.linalg.norm(episode.uav_quat)
        d.qvel[0:3] = episode.uav_vel
        d.qvel[3:6] = episode.uav_rate
        d.qpos[self._arm_qadr] = episode.arm_q
        servos, rotors = self._flight.servo_ids, self._flight.rotor_ids
        d.ctrl[servos] = episode.arm_q
        hover = spec.HOVER_THRUST / 4
        d.ctrl[rotors] = hover
        d.act[m.actuator_actadr[rotors]] = hover  # rotors spun up: the episode starts in flight
        self._target_pos = np.array(episode.target_pos, dtype=float)
        self._target_normal = np.array(episode.target_normal, dtype=float)
        self._flight.reset(yaw_of_quat(d.qpos[3:7]))
        drawn = self._draw_faults()
        self._wind.reset(self.np_random)
        self._prev_action = np.zeros(ACTION_DIM)
        self._prev_action[0] = spec.thrust_to_action(spec.HOVER_THRUST)
        self._prev_action[4:6] = episode.arm_q / spec.JOINT_RANGE[1]
        self._time = 0.0
        self._steps = 0
        self._hold = 0.0
        self._succeeded = False
        if self._faults is not None:
            self._faults.reset(self.np_random, self._prev_action, self._episode_seconds())
        mujoco.mj_forward(m, d)
        self._flight.rate_ctrl.reset()
        info = self._get_info(flower_contact=False, reason=None)
        return self._get_obs(), info if drawn is None else {**info, "faults": drawn}

    def step(self, action):
        a, applied = self._begin_step(action)
        contact, crash = self._flight.step(applied, self._contacts)
        mujoco.mj_kinematics(self.model, self.data)  # site and body poses of the final state
        return self._finish_step(a, contact, crash)

    def _begin_step(self, action) -> tuple[np.ndarray, np.ndarray]:
        """The step before the physics: the checked action ``a`` and the one that reaches the vehicle
        (``applied``: the command delay and rotor faults), the wind's drag force set."""
        if self._episode is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = self._check_action(action)
        self._apply_wind()
        applied = a if self._faults is None else self._faults.command(a, self._time)
        return a, applied

    def _finish_step(self, a: np.ndarray, contact: bool, crash: bool):
        """The step after the physics (its substeps and ``mj_kinematics``): time and gusts advance,
        then termination, info, success, reward and observation; returns ``step``'s five values.
        (The batched env, :mod:`skygrip_env.vector_env`, runs the physics of many envs at once
        between the two halves.)"""
        m, d = self.model, self.data
        self._time += self.control_dt
        self._steps += 1
        self._wind.advance(self.control_dt)
        reason = termination_reason(d, self._body_id, contact, crash)
        if reason == "non_finite":
            recover_from_divergence(m, d)
        prev_action, self._prev_action = self._prev_action, a  # the observation shows this action
        info = self._get_info(contact, reason)
        just_succeeded = self._advance_success(info, reason)
        reward, terms = self._get_reward(info, a, prev_action, failed=reason is not None,
                                         just_succeeded=just_succeeded)
        info.update(terms)
        # After the success update (a mission's observation shows which flowers are done);
        # neither the info nor the reward draws from the RNG, so the draws keep their order.
        obs = self._get_obs()
        terminated = reason is not None or (self.terminate_on_success and self._succeeded)
        if reason is None and self._succeeded and self.terminate_on_success:
            info["termination_reason"] = "success"
        return obs, reward, terminated, self._truncated(), info

    # ------------------------------------------------------------------ step parts
    def _check_action(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (ACTION_DIM,):
            raise ActionError(f"action has shape {a.shape}; expected ({ACTION_DIM},) in [-1, 1]")
        if not np.isfinite(a).all():
            raise ActionError(f"action={a.tolist()} holds NaN or inf; expected finite values in [-1, 1]")
        # Same as np.clip for finite input, without its Python-level wrapper (~1 us).
        return np.minimum(np.maximum(a, -1.0), 1.0)

    def _apply_wind(self) -> None:
        force = drag_force(self.data.qvel[0:3], self._wind.velocity)
        self.data.xfrc_applied[self._body_id, 0:3] = force

    # ------------------------------------------------------------------ observation
    def _get_obs(self):
        state = self._observer.state(self.data, self.data.site_xpos[self._ee_site], self._prev_action,
                                     self._target_pos, self._target_normal, self.np_random)
        if self.obs_mode == "state":
            return state
        if self.obs_mode == "goal":
            ee = self.data.site_xpos[self._ee_site].astype(np.float32)
            return {"observation": state, "achieved_goal": ee.copy(),
                    "desired_goal": self._target_pos.astype(np.float32)}
        rgb, depth = self.render_camera()
        return {"state": state, "rgb": rgb, "depth": depth[..., None]}

    def render_camera(self, noise: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """RGB (uint8 H x W x 3) and metric depth (float32 H x W, 0 = no return) of the arm camera.

        Depth noise: N(0, depth_noise_std * z^2) plus missing pixels with
        probability ``depth_missing_prob``; readings outside the sensor range
        [CAMERA_NEAR, CAMERA_FAR] read 0, like a RealSense. ``noise=False``
        (e.g. for videos) draws nothing from the env's RNG, so it leaves the
        episode unchanged.
        """
        rng = self.np_random if noise else None
        rgb, depth = self._camera.render(self.data, rng)
        if self._faults is not None:
            rgb, depth = self._faults.corrupt(rgb, depth, self.data, self._time, rng)
        return rgb, depth

    # ------------------------------------------------------------------ info & reward
    def _get_info(self, flower_contact: bool, reason: str | None) -> dict[str, Any]:
        d = self.data
        ee = d.site_xpos[self._ee_site].copy()
        diff = ee - self._target_pos
        error = math.sqrt(diff.dot(diff))  # what np.linalg.norm computes, without its overhead
        succeeded = getattr(self, "_succeeded", False)
        return {
            "is_success": succeeded,
            "within_tolerance": bool(error <= self.success_threshold and not flower_contact),
            "ee_error": error,
            "ee_clearance": head_clearance(ee, self._head_fronts),
            "ee_pos": ee,
            "target_pos": self._target_pos.copy(),
            "target_normal": self._target_normal.copy(),
            "uav_pos": d.qpos[0:3].copy(),
            "uav_quat": d.qpos[3:7].copy(),
            "arm_q": d.qpos[self._arm_qadr].copy(),
            "flower_contact": bool(flower_contact),
            "termination_reason": reason,
            "time": self._time,
            "hold_time": getattr(self, "_hold", 0.0),
            "success_held": succeeded,
            "wind_velocity": self._wind.velocity.copy(),
        }

    def _episode_limit(self) -> int | None:
        """The registered ``max_episode_steps`` (gym.make hands the unwrapped env a spec without it)."""
        registered = gym.registry.get(self.spec.id) if self.spec is not None else None
        return registered.max_episode_steps if registered is not None else None

    def _truncated(self) -> bool:
        """Whether the env itself ends the episode on time (the registered ids leave it to
        Gymnasium's TimeLimit; the mission sets its own limit)."""
        return False

    def _episode_seconds(self) -> float:
        limit = self._episode_limit()
        return (limit or 500) * self.control_dt

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        if self._view_renderer is None:
            width, height = self.render_size
            self._view_renderer = Renderer(self.model, width, height, "quadrotor/chase",
                                           geom_groups=(0, 1, 2), shadows=self.render_shadows)
        rgb, depth = self._view_renderer.render(self.data, depth=self.render_mode == "depth_array")
        return rgb if self.render_mode == "rgb_array" else depth

    def close(self) -> None:
        self._camera.close()
        if self._view_renderer is not None:
            self._view_renderer.close()
        self._view_renderer = None

    def __getstate__(self):
        # Pickle by constructor arguments (EzPickle); GL state never travels.
        return EzPickle.__getstate__(self)
