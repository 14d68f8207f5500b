"""Assemble the SkyGrip MuJoCo model with dm_control's PyMJCF.

The room comes from ``assets/farm.xml``, the robot from ``assets/quadrotor.xml``
(masses, lengths, gains and limits are overwritten from :mod:`robot_spec`), and
each sunflower is built here from primitive geoms as three mocap bodies, so its
pose, height and size can be randomized at reset without moving static geoms:

* ``flower{i}_base`` - pedestal and pot (collides with the robot),
* ``flower{i}_stem`` - the stem capsule (collides),
* ``flower{i}_head`` - the seed disc, the petal ring and the sepal; its local
  +z is the facing normal and the site ``flower{i}_pollination`` sits at the
  front centre of the seed disc.

Every flower geom that is drawn is also its own collision geom (primitives
only: box, cylinder, capsule, ellipsoid), so what looks like contact is
contact: there is no separate, simplified collision shape to lag behind the
drawn surface.

Flower geoms are compiled at their largest size and only shrunk at reset, so
the compile-time collision bounds (rbound, AABB, BVH) stay conservative.

Collision bits (contype/conaffinity): robot 1/0, room 2/1, flower 4/3: only
robot-room, robot-flower and flower-room pairs can collide.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # dm_control is imported where a model is built, not with the figures
    from dm_control import mjcf

from skygrip_env import farm_layout as farm
from skygrip_env import robot_spec as spec

ROBOT_GEOM_GROUP = 1
FLOWER_GEOM_GROUP = 2

PEDESTAL_HALF_SIZE = (0.15, 0.15, 0.25)  # m
POT_RADIUS, POT_HALF_HEIGHT = 0.11, 0.07  # m
STEM_RADIUS = 0.012  # m
STEM_TOP_BEHIND_DISC = 0.035  # m, the stem meets the head behind the seed disc
HEAD_RADIUS_MIN, HEAD_RADIUS_MAX = 0.075, 0.15  # m (head diameter 0.15-0.30 m)
DISC_FRACTION = 0.42  # seed disc radius / head radius
DISC_FRONT = 0.006  # m, front face of the seed disc along the facing normal
HEAD_HEIGHT_MAX = 1.9  # m, highest disc centre a flower can have
NUM_PETALS = 18
PETAL_HALF_THICKNESS = 0.003  # m
PETAL_CENTER = -0.004  # m along the normal: petal fronts lie 7 mm behind the disc face
SEPAL_HALF_THICKNESS = 0.012  # m
SEPAL_CENTER = -0.02  # m along the normal
HEAD_DEPTH = DISC_FRONT - (SEPAL_CENTER - SEPAL_HALF_THICKNESS)  # m, disc front face to sepal back
BASE_TOP = 2 * PEDESTAL_HALF_SIZE[2] + 2 * POT_HALF_HEIGHT  # m, where the stem starts

_FLOWER_CONTYPE, _FLOWER_CONAFFINITY = 4, 3


@dataclasses.dataclass(frozen=True)
class SceneOptions:
    """What the compiled model depends on."""

    num_flowers: int = 1
    offscreen_width: int = 640
    offscreen_height: int = 480
    #: The mission's farm: two tiered benches (mocap, movable out of the room) and a home pad.
    benches: bool = False
    #: The last ``buds`` flowers are drawn as closed green buds (distractors of the mission).
    buds: int = 0


def _asset_path(name: str) -> str:
    """Path of an asset part: packaged in the wheel, or the repository's ``assets/``."""
    here = Path(__file__).resolve().parent
    packaged = here / "assets" / name
    return str(packaged if packaged.is_file() else here.parent / "assets" / name)


def _apply_robot_spec(robot: mjcf.RootElement) -> None:
    """Overwrite the robot part's physical figures with those of robot_spec."""
    body = robot.find("body", "uav")
    body.inertial.mass = spec.BODY_MASS
    body.inertial.diaginertia = spec.BODY_INERTIA
    robot.find("geom", "frame").size = spec.BODY_HALF_SIZE
    for i, pos in enumerate(spec.ROTOR_POSITIONS):
        robot.find("site", f"rotor{i}").pos = pos
        robot.find("geom", f"prop{i}").pos = pos + np.array([0.0, 0.0, 0.01])
        robot.find("geom", f"prop{i}").size = (spec.ROTOR_RADIUS, 0.003)
        act = robot.find("actuator", f"rotor{i}")
        act.gear = (0, 0, 1, 0, 0, spec.ROTOR_YAW_SIGNS[i] * spec.ROTOR_YAW_COEFF)
        act.ctrlrange = (0.0, spec.ROTOR_MAX_THRUST)
        act.dynprm = (spec.ROTOR_TIME_CONSTANT,)
    link1, link2, tip = (robot.find("body", n) for n in ("link1", "link2", "tip"))
    link1.pos = spec.ARM_BASE
    link1.inertial.mass = spec.LINK1_MASS
    link1.inertial.pos = (0.0, 0.0, -spec.LINK1_LENGTH / 2)
    robot.find("geom", "link1").fromto = (0, 0, 0, 0, 0, -spec.LINK1_LENGTH)
    link2.pos = (0.0, 0.0, -spec.LINK1_LENGTH)
    link2.inertial.mass = spec.LINK2_MASS
    robot.find("geom", "link2").fromto = (0, 0, 0, 0, 0, -spec.LINK2_LENGTH)
    tip.pos = (0.0, 0.0, -spec.LINK2_LENGTH)
    robot.find("site", "ee").pos = spec.EE_OFFSET
    # The end-effector site is the centre of the plate's emitting (front) face, so the
    # site's clearance to a flower is the plate's.
    plate = robot.find("geom", "plate")
    plate.pos = spec.EE_OFFSET - np.array([spec.PLATE_HALF_SIZE[0], 0.0, 0.0])
    plate.size = spec.PLATE_HALF_SIZE
    cam = robot.find("camera", "arm_camera")
    cam.pos = spec.CAMERA_OFFSET
    cam.fovy = spec.CAMERA_FOVY
    for j in (1, 2):
        joint = robot.find("joint", f"arm_joint{j}")
        joint.range = spec.JOINT_RANGE
        joint.damping = spec.JOINT_DAMPING[j - 1]
        servo = robot.find("actuator", f"servo{j}")
        servo.kp = spec.SERVO_KP[j - 1]
        servo.ctrlrange = spec.JOINT_RANGE
        torque = spec.SERVO_TORQUE[j - 1]
        servo.forcerange = (-torque, torque)


def _add_flower(root: mjcf.RootElement, i: int, bud: bool = False) -> None:
    """Add flower ``i`` as three mocap bodies at their compile-time (largest) size.

    A ``bud`` is the same shape in green: a flower not in bloom, an obstacle but no target.
    """
    flower = dict(contype=_FLOWER_CONTYPE, conaffinity=_FLOWER_CONAFFINITY, group=FLOWER_GEOM_GROUP)
    petal, disc = ("bud_petal", "bud_disc") if bud else ("petal", "disc")
    wb = root.worldbody
    base = wb.add("body", name=f"flower{i}_base", mocap=True, pos=(0, 0, -10 - i))
    base.add("geom", name=f"flower{i}_pedestal", type="box", size=PEDESTAL_HALF_SIZE,
             pos=(0, 0, PEDESTAL_HALF_SIZE[2]), material="pedestal", **flower)
    base.add("geom", name=f"flower{i}_pot", type="cylinder", size=(POT_RADIUS, POT_HALF_HEIGHT),
             pos=(0, 0, 2 * PEDESTAL_HALF_SIZE[2] + POT_HALF_HEIGHT), material="pot", **flower)
    stem_half = (HEAD_HEIGHT_MAX - BASE_TOP) / 2
    stem = wb.add("body", name=f"flower{i}_stem", mocap=True, pos=(0, 0, -10 - i))
    stem.add("geom", name=f"flower{i}_stem", type="capsule", size=(STEM_RADIUS, stem_half),
             material="stem", **flower)
    head = wb.add("body", name=f"flower{i}_head", mocap=True, pos=(0, 0, -10 - i))
    head.add("geom", name=f"flower{i}_sepal", type="cylinder",
             size=(0.5 * HEAD_RADIUS_MAX, SEPAL_HALF_THICKNESS), pos=(0, 0, SEPAL_CENTER), material="sepal",
             **flower)
    head.add("geom", name=f"flower{i}_disc", type="cylinder",
             size=(DISC_FRACTION * HEAD_RADIUS_MAX, DISC_FRONT), pos=(0, 0, 0.0), material=disc, **flower)
    for k in range(NUM_PETALS):
        angle = 2 * np.pi * k / NUM_PETALS
        head.add("geom", name=f"flower{i}_petal{k}", type="ellipsoid",
                 size=_petal_size(HEAD_RADIUS_MAX), pos=_petal_pos(HEAD_RADIUS_MAX, angle),
                 euler=(0, 0, angle), material=petal, **flower)
    head.add("site", name=f"flower{i}_pollination", pos=(0, 0, DISC_FRONT), size=(0.005,), group=4)


def _petal_size(head_radius: float) -> tuple[float, float, float]:
    length = 0.5 * (1 - DISC_FRACTION) * head_radius
    return (length * 1.05, 0.28 * length + 0.004, PETAL_HALF_THICKNESS)


def _petal_pos(head_radius: float, angle: float) -> tuple[float, float, float]:
    r = head_radius * (DISC_FRACTION + 0.5 * (1 - DISC_FRACTION)) * 0.98
    return (r * np.cos(angle), r * np.sin(angle), PETAL_CENTER)


def petal_layout(head_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Sizes (NUM_PETALS, 3) and local positions (NUM_PETALS, 3) of the petals."""
    angles = 2 * np.pi * np.arange(NUM_PETALS) / NUM_PETALS
    sizes = np.tile(_petal_size(head_radius), (NUM_PETALS, 1))
    positions = np.array([_petal_pos(head_radius, a) for a in angles])
    return sizes, positions


class FlowerHandles:
    """Ids of flower ``index``'s mocap bodies and resizable geoms in a compiled model; places it."""

    def __init__(self, model, index: int) -> None:
        m = model
        self.mocap = {part: m.body(f"flower{index}_{part}").mocapid[0] for part in ("base", "stem", "head")}
        self.geoms = {name: m.geom(f"flower{index}_{name}").id for name in ("stem", "sepal", "disc")}
        self.petals = [m.geom(f"flower{index}_petal{k}").id for k in range(NUM_PETALS)]

    def place(self, model, data, pose) -> None:
        """Move the flower's mocap bodies to ``pose`` (a FlowerPose) and shrink its geoms to its size.

        Safe at any time between steps: only mocap poses and geom sizes change (the
        compile-time collision bounds, made at the largest size, stay conservative).
        """
        import mujoco

        m, d = model, data
        ids, geoms = self.mocap, self.geoms
        n = pose.normal
        center = np.asarray(pose.disc_center, dtype=float)
        stem_xy = center[:2] - STEM_TOP_BEHIND_DISC * n[:2]
        base = float(pose.base_z)
        half = 0.5 * (center[2] - base - BASE_TOP)
        d.mocap_pos[ids["base"]] = (stem_xy[0], stem_xy[1], base)
        d.mocap_pos[ids["stem"]] = (stem_xy[0], stem_xy[1], base + BASE_TOP + half)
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
        m.geom_size[geoms["disc"], 0] = DISC_FRACTION * r
        sizes, positions = petal_layout(r)
        m.geom_size[self.petals] = sizes
        m.geom_pos[self.petals] = positions


def _add_benches(root: mjcf.RootElement) -> None:
    """The mission farm's benches (:mod:`skygrip_env.farm_layout`) as mocap bodies, and the home pad.

    Bench geoms are room geoms (touching one is a crash); ``bench{b}`` bodies move out
    of the room for ``layout="random"``. The pad is drawn only (no collision).
    """
    room = dict(contype=2, conaffinity=1, group=0)
    for b, cy in enumerate(farm.BENCH_CENTERS_Y):
        body = root.worldbody.add("body", name=f"bench{b}", mocap=True, pos=(0, cy, 0))
        for name, (half, cz), material in (("lower", farm.LOWER_TIER, "bench"),
                                           ("upper", farm.UPPER_TIER, "bench_top")):
            body.add("geom", name=f"bench{b}_{name}", type="box", size=half, pos=(0, 0, cz),
                     material=material, **room)
    pad = farm.HOME_PAD
    root.worldbody.add("geom", name="home_pad", type="cylinder", size=(farm.HOME_PAD_RADIUS, 0.003),
                       pos=(pad[0], pad[1], 0.003), material="pad", contype=0, conaffinity=0, group=0)


def _look_at_xyaxes(eye: np.ndarray, target: np.ndarray) -> tuple[float, ...]:
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return (*right, *up)


def build_mjcf(options: SceneOptions = SceneOptions()) -> mjcf.RootElement:
    """The scene as a PyMJCF model (compile it with ``mjcf.Physics`` or ``to_xml_string``)."""
    from dm_control import mjcf

    root = mjcf.from_path(_asset_path("farm.xml"))
    root.model = "skygrip"
    root.option.timestep = 0.002
    root.option.integrator = "implicitfast"
    root.visual.get_children("global").offwidth = options.offscreen_width
    root.visual.get_children("global").offheight = options.offscreen_height
    for i in range(options.num_flowers):
        _add_flower(root, i, bud=i >= options.num_flowers - options.buds)
    if options.benches:
        _add_benches(root)
    robot = mjcf.from_path(_asset_path("quadrotor.xml"))
    _apply_robot_spec(robot)
    chase = robot.find("camera", "chase")
    chase.xyaxes = _look_at_xyaxes(np.asarray(chase.pos, float), np.array([0.0, 0.0, -0.15]))
    frame = root.worldbody.attach(robot)
    frame.pos = (0.0, 0.0, 1.0)
    frame.add("freejoint", name="uav_free")
    return root


def build_model_xml(options: SceneOptions = SceneOptions()) -> tuple[str, dict[str, bytes]]:
    """MJCF XML of the scene and the asset files it references."""
    root = build_mjcf(options)
    return root.to_xml_string(), root.get_assets()
