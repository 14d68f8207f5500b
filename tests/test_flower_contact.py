"""What looks like contact is contact: probes of every flower surface with the real robot.

The robot is teleported, level and facing the surface, so that the end-effector
site (the centre of the plate's front face) sits a given distance in front of a
drawn surface; one env step then tells whether the env reports a flower contact.
1 mm inside must touch, 1 mm outside must not (the collision geometry is the
drawn geometry), and 3 cm in front is clear.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from skygrip_env import FlowerPose, facing_yaw, scene, standoff_uav_pos

CENTER = np.array([0.0, 0.0, 1.6])  # disc centre of the probed flower (m)
NORMAL = np.array([1.0, 0.0, 0.0])  # it faces +x (yaw 0): the pedestal's faces are axis-aligned
UP = np.array([0.0, 0.0, 1.0])
RADIUS = scene.HEAD_RADIUS_MAX
_G = mujoco.mjtGeom
PRIMITIVES = {int(t) for t in (_G.mjGEOM_SPHERE, _G.mjGEOM_CAPSULE, _G.mjGEOM_ELLIPSOID, _G.mjGEOM_CYLINDER,
                               _G.mjGEOM_BOX)}


def _stem_axis_xy() -> np.ndarray:
    return CENTER[:2] - scene.STEM_TOP_BEHIND_DISC * NORMAL[:2]


def _surface_point(part: str) -> np.ndarray:
    """A point on the drawn surface of ``part``, whose outward normal is NORMAL."""
    axis = np.array([*_stem_axis_xy(), 0.0])
    if part == "disc":
        return CENTER + scene.DISC_FRONT * NORMAL
    if part == "petal":  # petal 0 points up (head frame x = world up); its front-most point
        ring = RADIUS * (scene.DISC_FRACTION + 0.5 * (1 - scene.DISC_FRACTION)) * 0.98
        return CENTER + ring * UP + (scene.PETAL_CENTER + scene.PETAL_HALF_THICKNESS) * NORMAL
    if part == "stem":
        return axis + scene.STEM_RADIUS * NORMAL + np.array([0.0, 0.0, 0.95])
    if part == "pot":
        return axis + scene.POT_RADIUS * NORMAL + np.array([0.0, 0.0, 2 * scene.PEDESTAL_HALF_SIZE[2] + 0.07])
    if part == "pedestal":
        return axis + scene.PEDESTAL_HALF_SIZE[0] * NORMAL + np.array([0.0, 0.0, 0.35])
    raise ValueError(part)


def _probe(make_env, place_vehicle, hover_action, part: str, gap: float) -> dict:
    env = make_env("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0)
    env.reset(seed=0)
    env.unwrapped.place_flower(0, FlowerPose(disc_center=CENTER, yaw=0.0, head_radius=RADIUS))
    ee = _surface_point(part) + gap * NORMAL
    yaw = facing_yaw(NORMAL)
    half = 0.5 * yaw
    place_vehicle(env, standoff_uav_pos(ee, yaw), quat=(math.cos(half), 0.0, 0.0, math.sin(half)))
    np.testing.assert_allclose(env.unwrapped.data.site("quadrotor/ee").xpos, ee, atol=1e-9)
    _, _, terminated, _, info = env.step(hover_action)
    return info | {"terminated": terminated}


@pytest.mark.parametrize("part", ["disc", "petal", "stem", "pot", "pedestal"])
def test_one_millimetre_inside_a_drawn_surface_is_contact(make_env, place_vehicle, hover_action, part):
    info = _probe(make_env, place_vehicle, hover_action, part, gap=-0.001)
    assert info["flower_contact"], part
    assert info["terminated"] and info["termination_reason"] == "flower_contact"
    assert not info["is_success"] and not info["within_tolerance"]


@pytest.mark.parametrize("part", ["disc", "petal", "stem", "pot", "pedestal"])
def test_one_millimetre_outside_a_drawn_surface_is_not_contact(make_env, place_vehicle, hover_action, part):
    info = _probe(make_env, place_vehicle, hover_action, part, gap=0.001)
    assert not info["flower_contact"], part
    assert info["termination_reason"] is None


@pytest.mark.parametrize("part", ["disc", "petal", "stem"])
def test_three_centimetres_in_front_is_clear(make_env, place_vehicle, hover_action, part):
    info = _probe(make_env, place_vehicle, hover_action, part, gap=0.03)
    assert not info["flower_contact"] and not info["terminated"], part


@pytest.mark.parametrize("gap", [-0.004, -0.001, 0.001, 0.03])
def test_ee_clearance_is_the_signed_distance_to_the_disc_face(make_env, place_vehicle, hover_action, gap):
    env = make_env("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0)
    env.reset(seed=0)
    env.unwrapped.place_flower(0, FlowerPose(disc_center=CENTER, yaw=0.0, head_radius=RADIUS))
    ee = _surface_point("disc") + gap * NORMAL
    yaw = facing_yaw(NORMAL)
    place_vehicle(env, standoff_uav_pos(ee, yaw), quat=(math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)))
    info = env.unwrapped.ground_truth_info()
    assert info["ee_clearance"] == pytest.approx(gap, abs=1e-9)


def test_ee_clearance_beside_the_head_is_the_distance_to_its_rim(make_env, place_vehicle):
    env = make_env("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0)
    env.reset(seed=0)
    env.unwrapped.place_flower(0, FlowerPose(disc_center=CENTER, yaw=0.0, head_radius=RADIUS))
    rim_gap, axial = 0.12, -0.02  # beside the head, within its depth
    side = np.array([0.0, 1.0, 0.0])
    ee = CENTER + scene.DISC_FRONT * NORMAL + (RADIUS + rim_gap) * side + axial * NORMAL
    place_vehicle(env, standoff_uav_pos(ee, 0.0))
    assert env.unwrapped.ground_truth_info()["ee_clearance"] == pytest.approx(rim_gap)
    ee = ee + 0.03 * NORMAL  # now beside and 1 cm in front of the front plane
    place_vehicle(env, standoff_uav_pos(ee, 0.0))
    assert env.unwrapped.ground_truth_info()["ee_clearance"] == pytest.approx(math.hypot(rim_gap, 0.01))


def test_every_drawn_flower_geom_collides_with_the_robot(make_env):
    """No visual-only flower part: each drawn flower geom is a collision geom (robot bit set)."""
    env = make_env("SkyGrip-Align-v0", num_flowers=2)
    model = env.unwrapped.model
    flower_geoms = [g for g in range(model.ngeom) if model.geom(g).name.startswith("flower")]
    assert len(flower_geoms) == 2 * (2 + 1 + 2 + scene.NUM_PETALS)  # pedestal, pot, stem, sepal, disc, petals
    for g in flower_geoms:
        assert model.geom_group[g] == scene.FLOWER_GEOM_GROUP, model.geom(g).name
        assert model.geom_conaffinity[g] & 1, model.geom(g).name  # collides with the robot (contype 1)
        assert model.geom_type[g] in PRIMITIVES, model.geom(g).name


def test_ee_clearance_behind_the_head_is_the_distance_to_its_back(make_env, place_vehicle):
    """Far behind a head (in line with it) is far from it, not deep inside."""
    env = make_env("SkyGrip-Align-v0", wind_speed=0.0, gust_std=0.0)
    env.reset(seed=0)
    env.unwrapped.place_flower(0, FlowerPose(disc_center=CENTER, yaw=0.0, head_radius=RADIUS))
    front = CENTER + scene.DISC_FRONT * NORMAL
    place_vehicle(env, standoff_uav_pos(front - 0.5 * NORMAL, 0.0))
    assert env.unwrapped.ground_truth_info()["ee_clearance"] == pytest.approx(0.5 - scene.HEAD_DEPTH)
