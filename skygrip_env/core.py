"""The core SkyGrip environment shared by every task.

A task subclass only says where the vehicle starts and where the target is
(:meth:`SkyGripEnv._sample_episode`); this class owns the model, the PX4-like
flight stack, wind, sensing, rewards, termination and rendering.
"""

from __future__ import annotations

import difflib
import functools
import math
from typing import Any

import gymnasium as gym
import mujoco  # after skygrip_env/__init__ chose MUJOCO_GL
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from skygrip_env import rewards, scene
from skygrip_env import robot_spec as spec
from skygrip_env.episode import EpisodeStart, FlowerPose
from skygrip_env.errors import ActionError, ConfigError, check_choice, check_range
from skygrip_env.flight_control import RateController, VelocityController
from skygrip_env.rendering import Renderer
from skygrip_env.spaces import ACTION_DIM, ROOM_HALF, ROOM_HEIGHT, field_slices, state_bounds
from skygrip_env.wind import Wind, drag_force

OBS_MODES = ("state", "rgbd", "goal")
ACTION_MODES = ("rates", "velocity", "motors")
REWARD_TYPES = ("dense", "sparse")
RENDER_MODES = ("rgb_array", "depth_array")
_DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                        mujoco.mjtWarning.mjWARN_BADQACC)

# State-noise scales per field, multiplied by state_noise_std.
_NOISE_SCALE = {"uav_pos": 1.0, "uav_quat": 0.2, "uav_vel": 2.0, "uav_rate": 5.0,
                "arm_q": 0.2, "arm_qvel": 2.0, "ee_pos": 1.0, "target_rel": 1.0}


class SkyGripEnv(gym.Env, EzPickle):
    """Base class; see the task classes (Hover, Approach, Align) for the documentation."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    #: Task defaults for the arguments whose signature default is ``None``.
    task_defaults: dict[str, Any] = {
        "wind_speed": 0.5, "gust_std": 0.25, "hold_time": 1.0,
        "depth_noise_std": 0.002, "depth_missing_prob": 0.01,
    }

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
        wind_speed: float | None = None,
        gust_std: float | None = None,
        gust_time_constant: float = 1.0,
        state_noise_std: float = 0.0,
        depth_noise_std: float | None = None,
        depth_missing_prob: float | None = None,
        **unknown: Any,
    ) -> None:
        if unknown:
            valid = sorted(self._argument_names())
            name = next(iter(unknown))
            close = difflib.get_close_matches(name, valid, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"unknown parameter {name!r}{hint}; valid parameters: {valid}")
        args = dict(locals())
        for key in ("self", "unknown", "__class__"):
            args.pop(key, None)
        EzPickle.__init__(self, **args)
        for key, value in self.task_defaults.items():
            if args.get(key) is None:
                args[key] = value
        self._validate(args)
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
        self.state_noise_std = float(state_noise_std)
        self.depth_noise_std = float(args["depth_noise_std"])
        self.depth_missing_prob = float(args["depth_missing_prob"])
        self.physics_dt = 1.0 / float(physics_rate)
        self.n_substeps = int(round(float(physics_rate) / float(control_rate)))
        self.control_dt = self.physics_dt * self.n_substeps
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.control_dt))}
        self._wind = Wind(float(args["wind_speed"]), float(args["gust_std"]), float(gust_time_constant))

        self._build_model()
        self._build_spaces()
        self._obs_renderer: Renderer | None = None
        self._view_renderer: Renderer | None = None
        self._prev_action = np.zeros(ACTION_DIM)
        self._episode: EpisodeStart | None = None
        self._flowers: list[FlowerPose] = []
        # (front-face centre, normal, radius) per flower head, for info["ee_clearance"].
        self._head_fronts: list = [((0.0, 0.0, -100.0), (1.0, 0.0, 0.0), 0.0)] * self.num_flowers
        if obs_mode == "goal":
            # Only here: SB3 treats any env with compute_reward as goal-conditioned.
            self.compute_reward = self._compute_reward

    # ------------------------------------------------------------------ setup
    @classmethod
    def _argument_names(cls) -> list[str]:
        import inspect

        sig = inspect.signature(SkyGripEnv.__init__)
        return [p for p in sig.parameters if p not in ("self", "unknown")]

    def _validate(self, a: dict[str, Any]) -> None:
        check_choice("obs_mode", a["obs_mode"], OBS_MODES)
        check_choice("action_mode", a["action_mode"], ACTION_MODES)
        check_choice("reward_type", a["reward_type"], REWARD_TYPES)
        check_choice("render_mode", a["render_mode"], (None, *RENDER_MODES))
        physics = check_range("physics_rate", a["physics_rate"], 100.0, 2000.0)
        control = check_range("control_rate", a["control_rate"], 5.0, physics)
        ratio = physics / control
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(
                f"physics_rate={physics} must be an integer multiple of control_rate={control}")
        for name in ("image_width", "image_height", "render_width", "render_height"):
            value = a[name]
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
                raise ConfigError(f"{name}={value!r} must be an integer in [16, 1920]")
            check_range(name, value, 16, 1920)
        if not isinstance(a["num_flowers"], (int, np.integer)) or isinstance(a["num_flowers"], bool):
            raise ConfigError(f"num_flowers={a['num_flowers']!r} must be an integer in [1, 4]")
        check_range("num_flowers", a["num_flowers"], 1, 4)
        check_range("standoff", a["standoff"], 0.0, 0.3)
        check_range("success_threshold", a["success_threshold"], 0.001, 1.0)
        check_range("hold_time", a["hold_time"], 0.0, 60.0)
        check_range("wind_speed", a["wind_speed"], 0.0, 5.0)
        check_range("gust_std", a["gust_std"], 0.0, 3.0)
        check_range("gust_time_constant", a["gust_time_constant"], 0.05, 60.0)
        check_range("state_noise_std", a["state_noise_std"], 0.0, 0.5)
        check_range("depth_noise_std", a["depth_noise_std"], 0.0, 0.1)
        check_range("depth_missing_prob", a["depth_missing_prob"], 0.0, 0.9)
        for name in ("render_shadows", "terminate_on_success"):
            if not isinstance(a[name], (bool, np.bool_)):
                raise ConfigError(f"{name}={a[name]!r} must be True or False")

    def _build_model(self) -> None:
        width = max(self.image_size[0], self.render_size[0])
        height = max(self.image_size[1], self.render_size[1])
        options = scene.SceneOptions(self.num_flowers, width, height)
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
        self._servo_ids = [m.actuator(f"quadrotor/servo{j}").id for j in (1, 2)]
        self._rotor_ids = [m.actuator(f"quadrotor/rotor{j}").id for j in range(4)]
        contype = m.geom_contype
        self._robot_geom = (contype == 1)
        self._flower_geom = (contype == 4)
        self._room_geom = (contype == 2)
        self._flower_ids = []
        for i in range(self.num_flowers):
            ids = {part: m.body(f"flower{i}_{part}").mocapid[0] for part in ("base", "stem", "head")}
            geoms = {name: m.geom(f"flower{i}_{name}").id
                     for name in ("stem", "sepal", "disc")}
            geoms["petals"] = [m.geom(f"flower{i}_petal{k}").id for k in range(scene.NUM_PETALS)]
            self._flower_ids.append((ids, geoms))
        # Rotational inertia about the body origin with the arm at rest (for the rate loop).
        mujoco.mj_forward(m, self.data)
        mass_matrix = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, self.data, mass_matrix)
        self._rate_ctrl = RateController(mass_matrix[3:6, 3:6], self.physics_dt)
        root = m.body_rootid[self._body_id]
        rot = self.data.xmat[self._body_id].reshape(3, 3)
        self._com_x = float((rot.T @ (self.data.subtree_com[root] - self.data.xpos[self._body_id]))[0])
        self._vel_ctrl = VelocityController(spec.TOTAL_MASS, self.physics_dt)

    def _build_spaces(self) -> None:
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self._slices = field_slices(self.obs_mode)
        low, high = state_bounds(self.obs_mode)
        self._state_low, self._state_high = low, high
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

    # ------------------------------------------------------------------ task hooks
    def _sample_episode(self, rng: np.random.Generator) -> EpisodeStart:
        raise NotImplementedError

    # ------------------------------------------------------------------ flowers
    @property
    def flowers(self) -> tuple[FlowerPose, ...]:
        """Ground truth: this episode's flowers (flower 0 carries the task's target)."""
        return tuple(self._flowers)

    def place_flower(self, index: int, pose: FlowerPose) -> None:
        """Scene control for tests and tools: move flower ``index`` to ``pose`` now.

        The task's target is not moved with it. Call between steps.
        """
        if not 0 <= index < self.num_flowers:
            raise ConfigError(f"index={index!r} is out of range; allowed: 0..{self.num_flowers - 1}")
        check_range("head_radius", pose.head_radius, scene.HEAD_RADIUS_MIN, scene.HEAD_RADIUS_MAX)
        check_range("disc_center z", pose.disc_center[2], scene.BASE_TOP + scene.HEAD_RADIUS_MAX,
                    scene.HEAD_HEIGHT_MAX)
        self._flowers[index] = pose
        self._place_flower(index, pose)
        mujoco.mj_kinematics(self.model, self.data)

    def _place_flower(self, i: int, pose: FlowerPose) -> None:
        """Move flower ``i``'s mocap bodies and shrink its geoms to ``pose``."""
        front = np.asarray(pose.disc_center, dtype=float) + scene.DISC_FRONT * pose.normal
        self._head_fronts[i] = (tuple(front.tolist()), tuple(pose.normal.tolist()), float(pose.head_radius))
        m, d = self.model, self.data
        ids, geoms = self._flower_ids[i]
        n = pose.normal
        center = np.asarray(pose.disc_center, dtype=float)
        stem_xy = center[:2] - scene.STEM_TOP_BEHIND_DISC * n[:2]
        half = 0.5 * (center[2] - scene.BASE_TOP)
        d.mocap_pos[ids["base"]] = (stem_xy[0], stem_xy[1], 0.0)
        d.mocap_pos[ids["stem"]] = (stem_xy[0], stem_xy[1], scene.BASE_TOP + half)
        d.mocap_pos[ids["head"]] = center
        # Head frame: local z = facing normal, local x = world up.
        up = np.array([0.0, 0.0, 1.0])
        rot = np.column_stack([up, np.cross(n, up), n])
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.reshape(-1))
        d.mocap_quat[ids["head"]] = quat
        m.geom_size[geoms["stem"], 1] = half
        r = pose.head_radius
        m.geom_size[geoms["sepal"], 0] = 0.5 * r
        m.geom_size[geoms["disc"], 0] = scene.DISC_FRACTION * r
        sizes, positions = scene.petal_layout(r)
        m.geom_size[geoms["petals"]] = sizes
        m.geom_pos[geoms["petals"]] = positions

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
        d.ctrl[self._servo_ids] = episode.arm_q
        hover = spec.HOVER_THRUST / 4
        d.ctrl[self._rotor_ids] = hover
        d.act[m.actuator_actadr[self._rotor_ids]] = hover  # rotors spun up: the episode starts in flight
        self._target_pos = np.array(episode.target_pos, dtype=float)
        self._target_normal = np.array(episode.target_normal, dtype=float)
        self._vel_ctrl.reset(self._yaw())
        self._wind.reset(self.np_random)
        self._prev_action = np.zeros(ACTION_DIM)
        self._prev_action[0] = spec.thrust_to_action(spec.HOVER_THRUST)
        self._prev_action[4:6] = episode.arm_q / spec.JOINT_RANGE[1]
        self._time = 0.0
        self._steps = 0
        self._hold = 0.0
        self._succeeded = False
        mujoco.mj_forward(m, d)
        self._rate_ctrl.reset()
        obs = self._get_obs()
        info = self._get_info(flower_contact=False, reason=None)
        return obs, info

    def step(self, action):
        if self._episode is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = self._check_action(action)
        m, d = self.model, self.data
        self._apply_wind()
        contact = crash = False
        servo = a[4:6] * spec.JOINT_RANGE[1]
        d.ctrl[self._servo_ids[0]] = servo[0]
        d.ctrl[self._servo_ids[1]] = servo[1]
        ctrl = d.ctrl
        qvel, qpos = d.qvel, d.qpos
        # Why the three loops: this runs n_substeps (10) times per step; hoisting the
        # mode test and binding callables to locals halves the Python cost per
        # substep. Setpoints are plain floats (numpy scalars are slower; same values).
        mj_step, n_substeps = mujoco.mj_step, self.n_substeps
        rotor_thrusts = self._rate_ctrl.rotor_thrusts
        if self.action_mode == "rates":
            thrust = spec.MAX_COLLECTIVE_THRUST * 0.5 * (float(a[0]) + 1.0)
            rate_sp = (a[1:4] * spec.MAX_BODY_RATES).tolist()
            self._set_com_compensation(thrust)
            for _ in range(n_substeps):
                rotor_thrusts(thrust, rate_sp, qvel[3:6].tolist(), ctrl)
                mj_step(m, d)
                if d.ncon:
                    c, k = self._classify_contacts()
                    contact |= c
                    crash |= k
        elif self.action_mode == "velocity":
            vel_sp = (a[0:3] * spec.MAX_VELOCITY).tolist()
            yaw_rate_sp = float(a[3]) * spec.MAX_YAW_RATE
            command = self._vel_ctrl.command
            self._set_com_compensation(spec.HOVER_THRUST)
            for _ in range(n_substeps):
                thrust_v, rate_v = command(vel_sp, yaw_rate_sp, qvel[0:3].tolist(), qpos[3:7].tolist())
                rotor_thrusts(thrust_v, rate_v, qvel[3:6].tolist(), ctrl)
                mj_step(m, d)
                if d.ncon:
                    c, k = self._classify_contacts()
                    contact |= c
                    crash |= k
        else:
            ctrl[0:4] = spec.ROTOR_MAX_THRUST * 0.5 * (a[0:4] + 1.0)
            for _ in range(n_substeps):
                mj_step(m, d)
                if d.ncon:
                    c, k = self._classify_contacts()
                    contact |= c
                    crash |= k
        mujoco.mj_kinematics(m, d)  # site and body poses of the final state
        self._time += self.control_dt
        self._steps += 1
        self._wind.advance(self.control_dt)
        reason = self._termination_reason(contact, crash)
        if reason == "non_finite":
            self._recover_from_divergence()
        prev_action, self._prev_action = self._prev_action, a  # the observation shows this action
        obs = self._get_obs()
        info = self._get_info(contact, reason)
        within = info["within_tolerance"]
        self._hold = self._hold + self.control_dt if within else 0.0
        # The hold completes on a step within tolerance (hold_time=0 succeeds on the first one).
        just_succeeded = within and not self._succeeded and self._hold >= self.hold_time - 1e-9
        self._succeeded = (self._succeeded or just_succeeded) and reason is None  # a failure undoes it
        info["hold_time"] = self._hold
        info["is_success"] = info["success_held"] = self._succeeded
        reward, terms = self._get_reward(info, a, prev_action, failed=reason is not None,
                                         just_succeeded=just_succeeded)
        info.update(terms)
        terminated = reason is not None or (self.terminate_on_success and self._succeeded)
        if reason is None and self._succeeded and self.terminate_on_success:
            info["termination_reason"] = "success"
        return obs, reward, terminated, False, info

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

    def _classify_contacts(self) -> tuple[bool, bool]:
        con = self.data.contact
        g1, g2 = con.geom1, con.geom2
        robot1, robot2 = self._robot_geom[g1], self._robot_geom[g2]
        flower = np.any((robot1 & self._flower_geom[g2]) | (robot2 & self._flower_geom[g1]))
        room = np.any((robot1 & self._room_geom[g2]) | (robot2 & self._room_geom[g1]))
        return bool(flower), bool(room)

    def _termination_reason(self, contact: bool, crash: bool) -> str | None:
        d = self.data
        # MuJoCo resets the data itself when qpos/qvel/qacc go bad: its warnings tell.
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))) or \
                any(d.warning[w].number > 0 for w in _DIVERGENCE_WARNINGS):
            return "non_finite"
        if contact:
            return "flower_contact"
        if crash:
            return "crash"
        x, y, z = d.qpos[0:3]
        if abs(x) > ROOM_HALF or abs(y) > ROOM_HALF or z > ROOM_HEIGHT or z < 0.0:
            return "out_of_room"
        if d.xmat[self._body_id][8] < 0.0:  # body z points down: flipped
            return "crash"
        return None

    def _recover_from_divergence(self) -> None:
        """Keep observations finite after the physics diverged (the episode is ending)."""
        d = self.data
        d.qpos[:] = np.nan_to_num(d.qpos, nan=0.0, posinf=0.0, neginf=0.0)
        d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0) if not np.any(d.qpos[3:7]) else d.qpos[3:7]
        d.qvel[:] = 0.0
        d.act[:] = 0.0
        mujoco.mj_forward(self.model, d)

    def _set_com_compensation(self, thrust: float) -> None:
        """Feed the rate loop the pitch torque that cancels ``thrust``'s moment about the CoM.

        The arm's forward bracket puts the centre of mass ``_com_x`` ahead of the thrust
        axis; collective thrust T then pitches the nose down with moment T x_c. The arm
        moves only in the body y-z plane, so x_c is a constant of the airframe and the
        compensation is a fixed trim, as a tuned autopilot carries (roll, which the arm
        does change, is left to the rate loop's integrator).
        """
        self._rate_ctrl.set_feedforward(0.0, -thrust * self._com_x)

    def _yaw(self) -> float:
        w, x, y, z = self.data.qpos[3:7]
        return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    # ------------------------------------------------------------------ observation
    def _state_vector(self) -> np.ndarray:
        d = self.data
        ee = d.site_xpos[self._ee_site]
        # Why: one concatenate and one gather (see _state_index) instead of eight
        # slices and fancy indices: a few us less per step, the same values.
        parts = [d.qpos, d.qvel, ee, self._prev_action]
        if self.obs_mode == "state":
            parts.append(self._target_pos - ee)
        if self.obs_mode in ("state", "goal"):
            parts.append(self._target_normal)
        state = np.concatenate(parts)[self._state_index]
        if self.state_noise_std > 0.0:
            state = self._add_state_noise(state)
        # np.clip without its Python wrapper (same result, NaN included).
        np.maximum(state, self._state_low, out=state)
        np.minimum(state, self._state_high, out=state)
        return state.astype(np.float32)

    @functools.cached_property
    def _state_index(self) -> np.ndarray:
        """Indices from concat(qpos, qvel, ee, prev_action[, target_rel][, normal]) to the state layout."""
        nq, nv = self.model.nq, self.model.nv
        ee = nq + nv
        index = [*range(0, 7), *range(nq, nq + 6), *self._arm_qadr, *(nq + j for j in self._arm_dadr),
                 *range(ee, ee + 3 + ACTION_DIM)]
        rest = ee + 3 + ACTION_DIM
        if self.obs_mode == "state":
            index += range(rest, rest + 3)
            rest += 3
        if self.obs_mode in ("state", "goal"):
            index += range(rest, rest + 3)
        return np.array(index, dtype=np.intp)

    def _add_state_noise(self, state: np.ndarray) -> np.ndarray:
        for name, scale in _NOISE_SCALE.items():
            s = self._slices.get(name)
            if s is not None:
                state[s] += self.np_random.normal(0.0, scale * self.state_noise_std, s.stop - s.start)
        quat = self._slices["uav_quat"]
        state[quat] /= np.linalg.norm(state[quat])
        return state

    def _get_obs(self):
        state = self._state_vector()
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
        if self._obs_renderer is None:
            width, height = self.image_size
            # Why no MSAA and no floor reflection: on the CPU (llvmpipe) they cost
            # ~6 of ~10 ms per 160x120 frame; the images differ only at edges and
            # by the floor's 5% reflectance. The chase view (render()) keeps both.
            self._obs_renderer = Renderer(
                self.model, width, height, "quadrotor/arm_camera",
                geom_groups=(0, scene.FLOWER_GEOM_GROUP), shadows=False,
                multisample=False, reflections=False)
        rgb, depth = self._obs_renderer.render(self.data)
        if noise and self.depth_noise_std > 0.0:
            depth = depth + self.np_random.standard_normal(depth.shape, dtype=np.float32) * (
                np.float32(self.depth_noise_std) * depth * depth)
        invalid = (depth < spec.CAMERA_NEAR) | (depth > spec.CAMERA_FAR)
        if noise and self.depth_missing_prob > 0.0:
            invalid |= self.np_random.random(depth.shape, dtype=np.float32) < self.depth_missing_prob
        depth[invalid] = 0.0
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
            "ee_clearance": self._ee_clearance(ee),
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

    def observe(self):
        """The observation of the current state, as :meth:`step` would return it.

        For tools that placed the camera or the vehicle themselves; in rgbd mode it
        renders (and draws depth noise from the env's RNG).
        """
        return self._get_obs()

    def place_vehicle(self, pos, quat=(1.0, 0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0), rate=(0.0, 0.0, 0.0),
                      arm_q=(0.0, 0.0), rotor_thrust: float = spec.HOVER_THRUST / 4) -> None:
        """Scene control for tests and tools: teleport the vehicle now.

        World position (m), orientation (wxyz, normalized here), world velocity (m/s),
        body rates (rad/s) and arm joints at rest at ``arm_q`` (rad, servo targets
        too); every rotor spun to ``rotor_thrust`` (N, motor lag state included).
        Call between steps; the episode's clock and hold are not touched.
        """
        m, d = self.model, self.data
        quat = np.asarray(quat, dtype=float)
        d.qpos[0:3] = pos
        d.qpos[3:7] = quat / np.linalg.norm(quat)
        d.qvel[:] = 0.0
        d.qvel[0:3] = vel
        d.qvel[3:6] = rate
        d.qpos[self._arm_qadr] = arm_q
        d.ctrl[self._servo_ids] = arm_q
        d.ctrl[self._rotor_ids] = rotor_thrust
        d.act[m.actuator_actadr[self._rotor_ids]] = rotor_thrust
        mujoco.mj_forward(m, d)

    def ground_truth_info(self) -> dict[str, Any]:
        """The ``info`` of the current state (errors, clearance, poses) without stepping.

        For tests and tools that placed the robot or a flower themselves; contact is
        only detected by :meth:`step`, so ``flower_contact`` reads False here.
        """
        mujoco.mj_kinematics(self.model, self.data)
        return self._get_info(flower_contact=False, reason=None)

    def _ee_clearance(self, ee: np.ndarray) -> float:
        """Signed distance (m) from ``ee`` to the nearest flower head's front face.

        Each head's front face is taken as a disc of the head's radius in the plane of
        the seed disc's front face (``flower_head_fronts``). In front of or behind that
        disc the distance is along the facing normal (negative: behind the front face,
        i.e. inside or through the head); beside it, the distance to its rim.
        Plain floats: a few microseconds per step for up to four flowers.
        """
        best = math.inf
        x, y, z = float(ee[0]), float(ee[1]), float(ee[2])
        for (fx, fy, fz), (nx, ny, nz), radius in self._head_fronts:
            rx, ry, rz = x - fx, y - fy, z - fz
            axial = rx * nx + ry * ny + rz * nz
            lx, ly, lz = rx - axial * nx, ry - axial * ny, rz - axial * nz
            beside = math.sqrt(lx * lx + ly * ly + lz * lz) - radius
            clearance = axial if beside <= 0.0 else math.hypot(beside, axial)
            best = min(best, clearance)
        return best

    def _success_reward(self, just_succeeded: bool) -> float:
        if not just_succeeded:
            return 0.0
        # gym.make hands the unwrapped env a spec without the TimeLimit: use the registered one.
        registered = gym.registry.get(self.spec.id) if self.spec is not None else None
        limit = registered.max_episode_steps if registered is not None else None
        if not (self.terminate_on_success and limit):
            return rewards.success_bonus(None)
        return rewards.success_bonus(max(limit - self._steps, 0))

    def _get_reward(self, info: dict, a: np.ndarray, prev_action: np.ndarray, failed: bool,
                    just_succeeded: bool):
        if self.obs_mode == "goal":
            # From the float32 goals the agent sees, so that compute_reward(achieved_goal,
            # desired_goal, info) reproduces this reward exactly (SB3's checker and HER need it).
            f32 = np.float32
            error = rewards.goal_error(info["ee_pos"].astype(f32), info["target_pos"].astype(f32))
        else:
            error = np.asarray(info["ee_error"])
        if self.reward_type == "sparse":
            success = error <= self.success_threshold and not info["flower_contact"]
            terms = {"reward_sparse": 0.0 if success else -1.0}
        else:
            tilt = 1.0 - float(self.data.xmat[self._body_id][8])
            terms = {
                **rewards.goal_terms(error),
                **rewards.other_terms(a, prev_action, tilt, failed, self._success_reward(just_succeeded)),
            }
        terms = {k: float(v) for k, v in terms.items()}
        return float(sum(terms.values())), terms

    def _compute_reward(self, achieved_goal, desired_goal, info):
        """Goal-conditioned reward (obs_mode="goal"), vectorized over leading dims.

        Goal-dependent terms are recomputed from the goals; the others (and, for
        the sparse reward, ``flower_contact``) are read from ``info`` (a dict, or
        an array/list of dicts as HER passes them). Terms are added in the order
        of :meth:`_get_reward`, so the step reward is reproduced exactly.
        """
        error = rewards.goal_error(achieved_goal, desired_goal)

        def from_info(key: str) -> np.ndarray:
            if isinstance(info, dict):
                return np.asarray(info.get(key, 0.0), dtype=np.float64)
            return np.array([i.get(key, 0.0) for i in info], dtype=np.float64).reshape(error.shape)

        if self.reward_type == "sparse":
            failed = (error > self.success_threshold) | (from_info("flower_contact") > 0.0)
            return -failed.astype(np.float64)
        reward = 0.0
        for term in rewards.goal_terms(error).values():
            reward = reward + term
        for key in rewards.OTHER_TERMS:
            reward = reward + from_info(key)
        return reward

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
        for renderer in (self._obs_renderer, self._view_renderer):
            if renderer is not None:
                renderer.close()
        self._obs_renderer = self._view_renderer = None

    def __getstate__(self):
        # Pickle by constructor arguments (EzPickle); GL state never travels.
        return EzPickle.__getstate__(self)
