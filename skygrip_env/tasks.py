"""The SkyGrip tasks: where the vehicle starts, where the target is.

Every task shares :class:`~skygrip_env.core.SkyGripEnv`; the class docstrings
below are the documentation (Gymnasium v5 form).
"""

from __future__ import annotations

import math

import numpy as np

from skygrip_env import config, scene
from skygrip_env.config import HOVER_NORMAL, HOVER_TARGET
from skygrip_env.core import SkyGripEnv
from skygrip_env.episode import EpisodeStart, FlowerPose
from skygrip_env.errors import SkyGripError
from skygrip_env.geometry import facing_yaw, pollination_point, standoff_uav_pos, yaw_quat

#: Disc centres of flowers stay inside |x| <= FLOWER_REGION[0], |y| <= FLOWER_REGION[1] (m).
FLOWER_REGION = (2.2, 2.0)
#: The vehicle starts inside |x| <= START_REGION[0], |y| <= START_REGION[1] (m).
START_REGION = (2.4, 2.25)
HEAD_RADIUS_RANGE = (scene.HEAD_RADIUS_MIN, scene.HEAD_RADIUS_MAX)  # m (head diameter 0.15-0.30 m)
DISC_HEIGHT_RANGE = (0.9, 1.7)  # m
MIN_FLOWER_SPACING = 1.2  # m between disc centres (horizontal)
#: Approach's start distance from the disc centre at ``start_spread=0`` (m): 0.2 m behind the standoff.
APPROACH_NEAR = 0.4


def _sample_flower(rng: np.random.Generator, avoid: list[np.ndarray], spacing: float) -> FlowerPose:
    for _ in range(1000):
        xy = rng.uniform(-1.0, 1.0, 2) * FLOWER_REGION
        pose = FlowerPose(
            disc_center=np.array([xy[0], xy[1], rng.uniform(*DISC_HEIGHT_RANGE)]),
            yaw=float(rng.uniform(-math.pi, math.pi)),
            head_radius=float(rng.uniform(*HEAD_RADIUS_RANGE)),
        )
        if all(np.linalg.norm(xy - p[:2]) >= spacing for p in avoid):
            return pose
    raise SkyGripError("could not place a flower; lower num_flowers")


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def _distractors(rng, count, keep_clear: list[np.ndarray], path=None) -> list[FlowerPose]:
    """Extra flowers, spaced from ``keep_clear`` points and away from the flight ``path``."""
    flowers: list[FlowerPose] = []
    for _ in range(count):
        for _ in range(1000):
            pose = _sample_flower(rng, keep_clear + [f.disc_center for f in flowers], MIN_FLOWER_SPACING)
            if path is None or _segment_distance(pose.disc_center[:2], *path) > 0.8:
                flowers.append(pose)
                break
        else:
            raise SkyGripError("could not place the distractor flowers; lower num_flowers")
    return flowers


def _inside(xy: np.ndarray, region=START_REGION) -> bool:
    return abs(xy[0]) <= region[0] and abs(xy[1]) <= region[1]


_COMMON_DOC = """
    ## Action space

    ``Box(-1, 1, (6,), float32)``; the meaning depends on ``action_mode``
    (PX4 offboard style; the inner loops run at ``physics_rate`` inside the env):

    | index | ``"rates"`` (default)          | ``"velocity"``              | ``"motors"``              |
    |-------|--------------------------------|-----------------------------|---------------------------|
    | 0     | collective thrust, 0..28 N     | v_x world, +-2 m/s          | rotor 0 (front-left) 0..7 N |
    | 1     | roll rate, +-4 rad/s (body)    | v_y world, +-2 m/s          | rotor 1 (front-right)     |
    | 2     | pitch rate, +-4 rad/s (body)   | v_z world, +-1 m/s          | rotor 2 (rear-right)      |
    | 3     | yaw rate, +-2 rad/s (body)     | yaw rate, +-2 rad/s         | rotor 3 (rear-left)       |
    | 4     | arm joint 1 target, +-1.6 rad  | same                        | same                      |
    | 5     | arm joint 2 target, +-1.6 rad  | same                        | same                      |

    Hover thrust is a[0] = -0.282 (10.06 N). Actions outside [-1, 1] are clipped;
    wrong shapes and NaN/inf raise ``skygrip_env.ActionError``.

    ## Observation space

    ``obs_mode="state"`` (default): ``Box(float32, (32,))``:

    | index | observation                               | min   | max  | unit  |
    |-------|-------------------------------------------|-------|------|-------|
    | 0-1   | UAV position x, y (world)                 | -3.5  | 3.5  | m     |
    | 2     | UAV position z (world)                    | -0.5  | 3.5  | m     |
    | 3-6   | UAV orientation quaternion wxyz (world)   | -1    | 1    |       |
    | 7-9   | UAV linear velocity (world)               | -20   | 20   | m/s   |
    | 10-12 | UAV body rates (body FLU)                 | -40   | 40   | rad/s |
    | 13-14 | arm joint angles                          | -1.75 | 1.75 | rad   |
    | 15-16 | arm joint velocities                      | -60   | 60   | rad/s |
    | 17-18 | end-effector position x, y (world)        | -4    | 4    | m     |
    | 19    | end-effector position z (world)           | -1    | 4    | m     |
    | 20-25 | previous action                           | -1    | 1    |       |
    | 26-28 | target minus end-effector (world)         | -10   | 10   | m     |
    | 29-31 | target facing normal (world, unit)        | -1    | 1    |       |

    ``obs_mode="rgbd"``: ``Dict(state=Box(26,)``
    (indices 0-25 above, no target), ``rgb=Box(0, 255, (H, W, 3), uint8)``,
    ``depth=Box(0, 5, (H, W, 1), float32)`` metric metres along the optical axis,
    0 = no return) from the arm camera (fovy 58 deg, ``image_width`` x
    ``image_height``, robot hidden). ``obs_mode="goal"``: ``Dict(observation=Box(29,)``
    (indices 0-25 and the facing normal), ``achieved_goal`` = end-effector position,
    ``desired_goal`` = target position) and ``compute_reward`` for HER.

    ## Rewards

    ``reward_type="dense"``: the sum of ``info["reward_distance"]``
    (1 - tanh(e / 0.3 m) for end-effector error e), ``reward_precision``
    (0.5 exp(-(e / 0.05 m)^2)), ``reward_fine`` (0.5 exp(-(e / 0.01 m)^2)), ``reward_approach``
    (w (1 - tanh(e / 2 m)), w = ``approach_reward``, 0 by default), ``reward_action_rate`` (-0.02 |a - a_prev|^2),
    ``reward_tilt`` (-0.1 (1 - cos tilt)), ``reward_clearance`` (-w max(0, 1 - c / 0.025 m)^2,
    c = the clearance of the end-effector plate's nearest corner to a flower head,
    w = ``clearance_reward``, 0 by default), ``reward_facing`` (-w (1 - cos a), a = the angle
    between the plate's normal and the direction into the flower, w = ``facing_reward``, 0 by
    default), ``reward_closing`` (-w max(0, s - 3/s max(0, c - 0.01 m))^2, s = the vehicle's
    speed toward the flower, w = ``closing_reward``, 0 by default), ``reward_failure`` (-10 on crash,
    flower contact, leaving the room or non-finite physics) and ``reward_success``
    (once, when the hold completes: +5, or, when that ends the episode, 2.0 (+ ``approach_reward``) per
    step left before the registered ``max_episode_steps``, at least 5). The goal terms are
    positive, so ending an episode early never pays. ``reward_type="sparse"``:
    ``reward_sparse`` = 0 within ``success_threshold`` else -1.

    ## Episode end

    Terminates on ``termination_reason`` ``"crash"`` (robot touches the room or
    flips), ``"flower_contact"`` (any robot geom touches any drawn part of a
    flower: every drawn flower geom is its own collision geom),
    ``"out_of_room"`` (|x|, |y| > 3 m, z < 0 or z > 3 m), ``"non_finite"``
    (the physics diverged; the env stays usable after ``reset()``) and, with
    ``terminate_on_success``, ``"success"`` once the hold completes.
    Truncation by ``max_episode_steps``.

    ## Success (the 5 cm metric)

    A step is within tolerance (``info["within_tolerance"]``) when the
    end-effector is within ``success_threshold`` of the target and no flower is
    touched. The episode succeeds when the end-effector stays within tolerance
    for ``hold_time`` seconds in a row (leaving the ball restarts the hold);
    ``info["is_success"]`` is True from that step on, unless the episode then
    fails (contact, crash, leaving the room). At the last step it is the
    episode's outcome, as stable-baselines3's ``EvalCallback`` and rl-zoo read
    it: an episode truncated inside the ball before the hold completes has not
    succeeded.

    ## Info

    Every step: ``is_success`` (the episode has succeeded so far, see above),
    ``within_tolerance`` (this step's test), ``ee_error`` (m, end-effector to
    target), ``ee_clearance`` (m, signed distance from the end-effector to the
    nearest flower head, a solid disc from the seed disc's face to the sepal's
    back: along the facing normal in front of it, to its surface beside or
    behind it, negative inside it), ``ee_pos``, ``target_pos``, ``target_normal``, ``uav_pos``,
    ``uav_quat`` (wxyz), ``arm_q``, ``flower_contact``, ``termination_reason``
    (str or None), ``time`` (s), ``hold_time`` (s, time within tolerance so far),
    ``success_held`` (the same as ``is_success``) and ``wind_velocity`` (world,
    m/s); after ``step`` the ``reward_*`` terms too.

    ## Arguments

{arguments}

    Unknown or invalid arguments raise ``skygrip_env.ConfigError`` naming the
    parameter and what is allowed.

    ## Version history

    * v0: initial release (SkyGrip 0.1).
"""


def _document(cls):
    """Append the shared sections, with the task's argument defaults (from :mod:`config`)."""
    table = config.arguments_table({**config.TASK_DEFAULTS, **cls.task_defaults})
    cls.__doc__ = cls.__doc__ + _COMMON_DOC.replace("{arguments}", table)
    return cls


@_document
class HoverEnv(SkyGripEnv):
    """SkyGrip-Hover-v0: hold the end-effector on a fixed point in free space under gusts.

    ## Description

    The quadrotor with its 2-DoF arm starts near a hover point, perturbed in
    position (+-0.3 m horizontally, +-0.2 m vertically), velocity (+-0.3 m/s),
    tilt (+-10 deg) and yaw (+-0.3 rad); the target is the fixed end-effector
    point (0, 0, 1.3) m facing +x (normal -x). Flowers stand elsewhere in the room.
    The episode succeeds when the end-effector stays within 5 cm for
    ``hold_time`` (2 s) under gusts. ``max_episode_steps`` = 500 (10 s).
    The target is this documented fixed point, so with ``obs_mode="rgbd"``
    there is nothing to perceive: agents use ``skygrip_env.HOVER_TARGET``.

    ## Starting state

    As above, arm at rest (q = 0) and rotors spun up to hover thrust.
    ``start_spread`` (0-1, default 1) scales the position, tilt, yaw and velocity
    perturbations: 0 starts at rest, level, with the end-effector on the target.
    """

    task_defaults = {**SkyGripEnv.task_defaults, "wind_speed": 0.0, "gust_std": 0.3, "hold_time": 2.0}

    def _sample_episode(self, rng: np.random.Generator) -> EpisodeStart:
        flowers = [_sample_flower(rng, [HOVER_TARGET], 1.3)]
        flowers += _distractors(rng, self.num_flowers - 1, [HOVER_TARGET, flowers[0].disc_center])
        s = self.start_spread  # the same draws at any spread; 1 keeps them bit for bit
        yaw = s * float(rng.uniform(-0.3, 0.3))
        roll, pitch = s * rng.uniform(-math.radians(10), math.radians(10), 2)
        offset = s * (rng.uniform(-1.0, 1.0, 3) * (0.3, 0.3, 0.2))
        return EpisodeStart(
            flowers=tuple(flowers),
            target_pos=HOVER_TARGET.copy(),
            target_normal=HOVER_NORMAL.copy(),
            uav_pos=standoff_uav_pos(HOVER_TARGET, 0.0) + offset,
            uav_quat=yaw_quat(yaw, roll, pitch),
            uav_vel=s * rng.uniform(-0.3, 0.3, 3),
        )


@_document
class ApproachEnv(SkyGripEnv):
    """SkyGrip-Approach-v0: fly 1-4 m to a sunflower and hold the end-effector on its target.

    ## Description

    The vehicle starts hovering 1-4 m from flower 0 (within +-50 deg of its
    facing direction), at 1.0-2.0 m height, its yaw within +-45 deg of the
    bearing to the flower, so the flower may start outside the camera's view.
    The target is the pollination point pushed out by ``standoff`` along the
    flower's facing normal; the UAV body ends 0.10-0.30 m from the flower
    (0.2 m at the nominal arm pose). Success: end-effector within 5 cm for
    ``hold_time`` (1 s) with no flower contact. ``max_episode_steps`` = 1000 (20 s).
    Wind (0.5 m/s mean, 0.25 m/s gusts) and depth noise are on by default.

    ## Starting state

    At rest (small velocity noise +-0.05 m/s), level, arm at q = 0.
    ``start_spread`` (0-1, default 1) narrows the start toward the flower: distance
    ``s * U(1, 4) + (1 - s) * 0.4`` m, heading and yaw spreads times ``s``, height
    blended toward the standoff's; 0 starts 0.4 m in front, facing the flower.
    """

    def _sample_episode(self, rng: np.random.Generator) -> EpisodeStart:
        s = self.start_spread  # the same draws at any spread; 1 keeps them bit for bit
        for _ in range(10000):
            flower = _sample_flower(rng, [], 0.0)
            n = flower.normal
            distance = s * rng.uniform(1.0, 4.0) + (1.0 - s) * APPROACH_NEAR
            heading = flower.yaw + s * rng.uniform(-math.radians(50), math.radians(50))
            start_xy = flower.disc_center[:2] + distance * np.array([math.cos(heading), math.sin(heading)])
            if _inside(start_xy):
                break
        else:
            raise SkyGripError("could not sample an Approach start")
        target = pollination_point(flower.disc_center, n) + self.standoff * n
        level = standoff_uav_pos(target, facing_yaw(n))[2]  # the body's height at the standoff
        start = np.array([start_xy[0], start_xy[1], s * rng.uniform(1.0, 2.0) + (1.0 - s) * level])
        bearing = math.atan2(*(flower.disc_center[:2] - start_xy)[::-1])
        yaw = bearing + s * rng.uniform(-math.radians(45), math.radians(45))
        path = (start_xy, flower.disc_center[:2])
        extra = _distractors(rng, self.num_flowers - 1, [flower.disc_center, start], path)
        return EpisodeStart(
            flowers=(flower, *extra),
            target_pos=target,
            target_normal=n,
            uav_pos=start,
            uav_quat=yaw_quat(yaw),
            uav_vel=rng.uniform(-0.05, 0.05, 3),
        )


@_document
class AlignEnv(SkyGripEnv):
    """SkyGrip-Align-v0: fine alignment of the end-effector from a nearby standoff.

    ## Description

    The vehicle starts hovering at the standoff in front of flower 0 with a
    residual error: +-0.1 m laterally and vertically, -0.02..+0.1 m along the
    facing normal (never into the flower), yaw +-5 deg, arm joints +-0.1 rad.
    The target is the pollination point pushed out by ``standoff`` along the
    facing normal. Success: end-effector within 5 cm for ``hold_time`` (1 s)
    with no flower contact. ``max_episode_steps`` = 400 (8 s). Wind and depth
    noise are on by default.

    ## Starting state

    As above, at rest, level. ``start_spread`` (0-1, default 1) scales the residual
    position, yaw and joint errors: 0 starts on the standoff.
    """

    def _sample_episode(self, rng: np.random.Generator) -> EpisodeStart:
        s = self.start_spread  # the same draws at any spread; 1 keeps them bit for bit
        for _ in range(10000):
            flower = _sample_flower(rng, [], 0.0)
            n = flower.normal
            target = pollination_point(flower.disc_center, n) + self.standoff * n
            yaw_ideal = facing_yaw(n)
            lateral = np.array([-n[1], n[0], 0.0])
            error = s * (rng.uniform(-0.02, 0.1) * n + rng.uniform(-0.1, 0.1) * lateral
                         + np.array([0.0, 0.0, rng.uniform(-0.1, 0.1)]))
            uav = standoff_uav_pos(target, yaw_ideal) + error
            if _inside(uav[:2]):
                break
        else:
            raise SkyGripError("could not sample an Align start")
        yaw = yaw_ideal + s * rng.uniform(-math.radians(5), math.radians(5))
        extra = _distractors(rng, self.num_flowers - 1, [flower.disc_center, uav])
        return EpisodeStart(
            flowers=(flower, *extra),
            target_pos=target,
            target_normal=n,
            uav_pos=uav,
            uav_quat=yaw_quat(yaw),
            arm_q=s * rng.uniform(-0.1, 0.1, 2),
        )
