"""Train the learned seed-disc detector (:mod:`skygrip_agents.perception.learned`) on SkyGrip frames.

Dataset: arm-camera RGB frames (160 x 120) of a private ``SkyGrip-Approach-v0``
model with four flowers and eight extra distractor bodies (yellow boxes and
leaves, brown and yellow discs), rendered exactly like ``obs_mode="rgbd"``.
Every sample is domain-randomized and then restored:

* lighting: diffuse colour/intensity and position of both lights, headlight
  ambient and diffuse;
* colours: tints of the room materials (floor, walls, racks, foliage, pots,
  stems, sepals), the petals (yellow to orange) and the seed discs;
* flowers: 1-4 in the room, head radius 0.07-0.15 m, height 0.7-1.9 m, any
  yaw; a second flower is often put next to or in front of the target, so
  heads overlap;
* distractors: 0-8 yellow/brown bodies near the flower or the camera, and
  the farm's yellow tags and leaves;
* viewpoints: camera 0.2-3 m from the target flower, up to +-80 deg off its
  facing direction (sometimes from behind), +-35 deg in elevation, aimed so the
  flower may sit anywhere in the image or partly out of it, body roll +-0.4 rad,
  arm angles +-0.6 rad; 20 % of the frames look at tags, distractors or walls.

Labels come from MuJoCo's segmentation render of the same camera: the pixels of
``flower{i}_disc`` give each disc's visible fraction (visible pixels / the area
of its projected rim ellipse, so occlusion and the image border count). A disc
is a positive if it faces the camera (cos > 0.2), is >= 50 % visible and its
centre (the projected pollination point) is in the image; any other disc with
visible pixels is "ignore" (no heatmap loss near it); the rest is background.
The ellipse (semi-axes, angle) is the projection of the disc's front rim.

Training: CenterNet losses (penalty-reduced focal loss on a Gaussian heatmap,
L1 on offsets / log radius / angle, BCE on the axis ratio), AdamW with a
one-cycle schedule, horizontal flips and colour/noise jitter; batch norm is
folded into the convs and the weights are saved as a float16 state dict, with a
``provenance.yml`` beside them (the command, commit and machine, the settings, the
train / validation metrics and the weights' sha256).

    nice -n 19 python scripts/train_detector.py [--samples 6000] [--epochs 8] [--seed 0] \
        [--out skygrip_agents/perception/weights/center_net.pt] [--threads 2]

Same seed, sample count, epochs and thread count -> the same weights.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import torch
import yaml
from torch import nn

import skygrip_env  # noqa: F401  (registers the SkyGrip-* ids)
from skygrip_agents.common import provenance, sha256
from skygrip_agents.perception import INPUT_SIZE, NUM_OUTPUTS, STRIDE, CenterNet, fold_batch_norm
from skygrip_env import FlowerPose, Renderer, place_camera, scene
from skygrip_env import robot_spec as spec

_W, _H = INPUT_SIZE
_GRID = (_H // STRIDE, _W // STRIDE)
_NUM_FLOWERS = 4
_NUM_DISTRACTORS = 8
_RANGE_BINS = ((0.2, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.0))
_EMPTY_FRACTION = 0.2
_ROOM_HALF, _ROOM_MARGIN = 3.0, 0.15  # m
_ROOM_MATERIALS = ("floor", "wall", "rack", "foliage", "pedestal", "pot", "stem", "sepal")
_RIM_POINTS = 32
_MIN_FACING, _MIN_VISIBLE = 0.2, 0.5


# ---------------------------------------------------------------- dataset
class DatasetScene:
    """A private Approach env whose model has extra distractor bodies; randomizes and labels frames."""

    def __init__(self) -> None:
        # The farm scene with rendering-only distractor bodies (never stepped): a box, an
        # ellipsoid and a cylinder each. Chase-view size as the env's default (320 x 240).
        root = scene.build_mjcf(scene.SceneOptions(_NUM_FLOWERS, 320, 240))
        for k in range(_NUM_DISTRACTORS):
            body = root.worldbody.add("body", name=f"distractor{k}", mocap=True, pos=(0, 0, -20 - k))
            for shape in ("box", "ellipsoid", "cylinder"):
                body.add("geom", name=f"distractor{k}_{shape}", type=shape, size=(0.05, 0.05, 0.05),
                         rgba=(1, 1, 0, 1), contype=0, conaffinity=0, group=0)
        model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
        model.opt.timestep = 0.002
        self.model, self.data = model, mujoco.MjData(model)
        self.flowers = [scene.FlowerHandles(model, i) for i in range(_NUM_FLOWERS)]
        m = model
        self.discs = [m.geom(f"flower{i}_disc").id for i in range(_NUM_FLOWERS)]
        self.heads = [m.body(f"flower{i}_head").id for i in range(_NUM_FLOWERS)]
        self.sites = [m.site(f"flower{i}_pollination").id for i in range(_NUM_FLOWERS)]
        self.flower_mocap = [[m.body(f"flower{i}_{p}").mocapid[0] for p in ("base", "stem", "head")]
                             for i in range(_NUM_FLOWERS)]
        self.distractor_mocap = [m.body(f"distractor{k}").mocapid[0] for k in range(_NUM_DISTRACTORS)]
        self.distractor_geoms = [[m.geom(f"distractor{k}_{s}").id for s in ("box", "ellipsoid", "cylinder")]
                                 for k in range(_NUM_DISTRACTORS)]
        self.farm_distractors = [g for g in range(m.ngeom) if any(t in (m.geom(g).name or "")
                                                                 for t in ("tag", "leaf"))]
        self.cam_id = m.camera("quadrotor/arm_camera").id
        self.mat = {name: m.material(name).id for name in (*_ROOM_MATERIALS, "petal", "disc", "tag",
                                                           "yellow_leaf")}
        self._saved = {f: getattr(m, f).copy() for f in ("light_diffuse", "light_pos", "light_dir",
                                                          "mat_rgba", "geom_rgba", "geom_size")}
        self._headlight = (m.vis.headlight.ambient.copy(), m.vis.headlight.diffuse.copy())
        # The env's observation renderer (groups 0 and 2, no shadows/MSAA/reflections).
        self.renderer = Renderer(m, _W, _H, "quadrotor/arm_camera", geom_groups=(0, scene.FLOWER_GEOM_GROUP),
                                 shadows=False, multisample=False, reflections=False)
        self.segmenter = mujoco.Renderer(m, _H, _W)
        self.segmenter.enable_segmentation_rendering()
        self.seg_option = mujoco.MjvOption()
        self.seg_option.geomgroup[:] = 0
        self.seg_option.geomgroup[0] = self.seg_option.geomgroup[scene.FLOWER_GEOM_GROUP] = 1
        self.K = spec.camera_intrinsics(_W, _H)

    def close(self) -> None:
        self.segmenter.close()
        self.renderer.close()

    # ------------------------------------------------------------ randomization
    def _restore(self) -> None:
        m = self.model
        for field, value in self._saved.items():
            getattr(m, field)[:] = value
        m.vis.headlight.ambient[:], m.vis.headlight.diffuse[:] = self._headlight

    def _randomize_looks(self, rng: np.random.Generator) -> None:
        m = self.model
        m.light_diffuse[:] *= rng.uniform(0.5, 1.5, (m.nlight, 1)) * rng.uniform(0.9, 1.1, (m.nlight, 3))
        m.light_pos[:, :2] += rng.normal(0.0, 0.6, (m.nlight, 2))
        m.light_dir[:, :2] += rng.normal(0.0, 0.2, (m.nlight, 2))
        m.vis.headlight.ambient[:] = rng.uniform(0.15, 0.5) * rng.uniform(0.9, 1.1, 3)
        m.vis.headlight.diffuse[:] = rng.uniform(0.15, 0.7) * rng.uniform(0.9, 1.1, 3)
        for name in _ROOM_MATERIALS:
            m.mat_rgba[self.mat[name], :3] *= rng.uniform(0.55, 1.0) * rng.uniform(0.8, 1.0, 3)
        # Petals (a yellow-orange gradient texture x rgba): keep them yellow to orange.
        m.mat_rgba[self.mat["petal"], :3] = (rng.uniform(0.85, 1.0), rng.uniform(0.7, 1.0),
                                             rng.uniform(0.3, 1.0))
        m.mat_rgba[self.mat["disc"], :3] = rng.uniform(0.6, 1.0) * rng.uniform(0.8, 1.0, 3)
        for name in ("tag", "yellow_leaf"):
            m.mat_rgba[self.mat[name], :3] = _yellowish(rng)

    def _place_flowers(self, rng: np.random.Generator) -> None:
        """Target flower 0 anywhere in the room; the others hidden, near it, or in front of it later."""
        for i in range(_NUM_FLOWERS):
            for j, mocap in enumerate(self.flower_mocap[i]):
                self.data.mocap_pos[mocap] = (0.0, 0.0, -10.0 - i - 0.1 * j)
        xy = rng.uniform(-1.0, 1.0, 2) * np.array([2.4, 2.3])
        self.target = FlowerPose(np.array([*xy, rng.uniform(0.7, 1.9)]), float(rng.uniform(-np.pi, np.pi)),
                                 float(rng.uniform(0.07, scene.HEAD_RADIUS_MAX)))
        self.flowers[0].place(self.model, self.data, self.target)

    def _place_neighbours(self, rng: np.random.Generator, cam: np.ndarray) -> None:
        """Flowers 1-3: often beside the target (heads overlap), sometimes between it and the camera."""
        p = self.target.disc_center
        for i in range(1, _NUM_FLOWERS):
            roll = rng.random()
            if roll < 0.45:
                continue
            if roll < 0.75:  # beside: 0.1-0.8 m away, at a similar height
                offset = rng.normal(0.0, 1.0, 3) * np.array([1.0, 1.0, 0.5])
                centre = p + rng.uniform(0.1, 0.8) * offset / np.linalg.norm(offset)
            elif roll < 0.9:  # in front, partly covering it
                t = rng.uniform(0.2, 0.8)
                side = rng.normal(0.0, 1.0, 3)
                centre = p + t * (cam - p) + rng.uniform(0.05, 0.3) * side / np.linalg.norm(side)
            else:  # anywhere
                centre = np.array([*rng.uniform(-2.4, 2.4, 2), rng.uniform(0.7, 1.9)])
            centre[2] = np.clip(centre[2], scene.BASE_TOP + 0.05, scene.HEAD_HEIGHT_MAX)
            if np.linalg.norm(centre - cam) < 0.15:
                continue
            to_cam = math.atan2(cam[1] - centre[1], cam[0] - centre[0])
            yaw = to_cam + rng.uniform(-1.5, 1.5) if rng.random() < 0.7 else rng.uniform(-np.pi, np.pi)
            self.flowers[i].place(self.model, self.data,
                                  FlowerPose(centre, float(yaw), float(rng.uniform(0.07, 0.15))))

    def _place_distractors(self, rng: np.random.Generator, cam: np.ndarray, look: np.ndarray) -> None:
        m, d = self.model, self.data
        count = rng.integers(0, _NUM_DISTRACTORS + 1)
        for k in range(_NUM_DISTRACTORS):
            geoms = self.distractor_geoms[k]
            m.geom_rgba[geoms, 3] = 0.0
            d.mocap_pos[self.distractor_mocap[k]] = (0.0, 0.0, -20.0 - k)
            if k >= count:
                continue
            if rng.random() < 0.5:  # in front of the camera
                ahead = look + rng.normal(0.0, 0.35, 3)
                pos = cam + rng.uniform(0.25, 2.0) * ahead / np.linalg.norm(ahead)
            else:  # near the target flower
                pos = self.target.disc_center + rng.normal(0.0, 0.4, 3)
            d.mocap_pos[self.distractor_mocap[k]] = pos
            quat = rng.normal(0.0, 1.0, 4)
            d.mocap_quat[self.distractor_mocap[k]] = quat / np.linalg.norm(quat)
            shape = rng.integers(3)
            g = geoms[shape]
            if shape == 2:  # a disc: brown (a seed disc without petals) or yellow
                r = rng.uniform(0.01, 0.08)
                m.geom_size[g] = (r, rng.uniform(0.002, 0.02), 0.0)
            else:
                m.geom_size[g] = rng.uniform(0.005, 0.08, 3)
            brown = shape == 2 and rng.random() < 0.5 or rng.random() < 0.15
            m.geom_rgba[g] = (*(_brownish(rng) if brown else _yellowish(rng)), 1.0)

    # ------------------------------------------------------------ camera
    def _flower_view(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray] | None:
        p = self.target.disc_center + scene.DISC_FRONT * self.target.normal
        lo, hi = _RANGE_BINS[rng.integers(len(_RANGE_BINS))]
        behind = rng.random() < 0.08
        for _ in range(30):
            dist = rng.uniform(lo, hi)
            azimuth = rng.uniform(100, 180) * rng.choice([-1, 1]) if behind else rng.uniform(-80, 80)
            direction = _rotate(self.target.normal, np.array([0.0, 0.0, 1.0]), math.radians(azimuth))
            side = np.cross(direction, [0.0, 0.0, 1.0])
            direction = _rotate(direction, side, math.radians(rng.uniform(-35, 35)))
            cam = p + dist * direction
            if not _inside_room(cam):
                continue
            look = -direction
            half_v = math.radians(spec.CAMERA_FOVY) / 2
            half_u = math.atan(math.tan(half_v) * _W / _H)
            right = np.cross(look, [0.0, 0.0, 1.0])
            right /= np.linalg.norm(right)
            look = _rotate(look, np.array([0.0, 0.0, 1.0]), rng.uniform(-1.05, 1.05) * half_u)
            look = _rotate(look, right, rng.uniform(-1.05, 1.05) * half_v)
            return cam, look
        return None

    def _empty_view(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        while True:
            if rng.random() < 0.6:
                target = self.data.geom_xpos[rng.choice(self.farm_distractors)].copy()
                off = _rotate(np.array([0.0, -np.sign(target[1]), 0.0]), np.array([0.0, 0.0, 1.0]),
                              rng.uniform(-0.9, 0.9))
                cam = target + rng.uniform(0.2, 1.5) * off + np.array([0.0, 0.0, rng.uniform(-0.3, 0.3)])
                look = target - cam + rng.normal(0.0, 0.1, 3)
            else:
                cam = np.array([*rng.uniform(-2.7, 2.7, 2), rng.uniform(0.3, 2.5)])
                yaw = rng.uniform(-np.pi, np.pi)
                look = np.array([math.cos(yaw), math.sin(yaw), rng.uniform(-0.6, 0.6)])
            if _inside_room(cam):
                return cam, look

    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, list[tuple], list[tuple]]:
        """One randomized frame: (rgb (H, W, 3) uint8, positives, ignores).

        Positives are ``(u, v, major, minor, angle)`` px/rad; ignores ``(u, v, reach)`` px.
        """
        self._restore()
        self._randomize_looks(rng)
        self._place_flowers(rng)
        mujoco.mj_forward(self.model, self.data)
        view = None if rng.random() < _EMPTY_FRACTION else self._flower_view(rng)
        cam, look = view if view is not None else self._empty_view(rng)
        self._place_neighbours(rng, cam)
        self._place_distractors(rng, cam, look / np.linalg.norm(look))
        place_camera(self, cam, look, rng.uniform(-0.4, 0.4), rng.uniform(-0.6, 0.6, 2))
        rgb, _ = self.renderer.render(self.data, depth=False)
        positives, ignores = self.labels()
        return rgb, positives, ignores

    # ------------------------------------------------------------ labels
    def segmentation(self) -> np.ndarray:
        """Geom id per pixel (-1 = none), (H, W)."""
        self.segmenter.update_scene(self.data, camera=self.cam_id, scene_option=self.seg_option)
        seg = self.segmenter.render()
        # int(): against the enum object numpy compares element by element (~10 ms a frame).
        return np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)

    def labels(self) -> tuple[list[tuple], list[tuple]]:
        m, d = self.model, self.data
        seg = self.segmentation()
        cam_pos, r_wc = d.cam_xpos[self.cam_id], d.cam_xmat[self.cam_id].reshape(3, 3)
        angles = 2 * np.pi * np.arange(_RIM_POINTS) / _RIM_POINTS
        positives, ignores = [], []
        for i in range(_NUM_FLOWERS):
            visible = int(np.count_nonzero(seg == self.discs[i]))
            if visible == 0:
                continue
            radius = float(m.geom_size[self.discs[i], 0])
            rot = d.xmat[self.heads[i]].reshape(3, 3)
            centre = d.site_xpos[self.sites[i]]
            rim_local = radius * np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], 1)
            rim = centre + rim_local @ rot.T
            uv, depth = self._project(np.vstack([centre, rim]), cam_pos, r_wc)
            u, v = uv[0]
            facing = float(np.dot(rot[:, 2], cam_pos - centre) / np.linalg.norm(cam_pos - centre))
            if np.any(depth <= 0.02):
                ignores.append((u, v, 40.0))
                continue
            spread = np.cov((uv[1:] - uv[1:].mean(0)).T, bias=True)
            eigval, eigvec = np.linalg.eigh(spread)
            major, minor = math.sqrt(2 * max(eigval[1], 1e-6)), math.sqrt(2 * max(eigval[0], 1e-6))
            angle = math.atan2(eigvec[1, 1], eigvec[0, 1])
            fraction = visible / max(math.pi * major * minor, 1.0)
            inside = 0.0 <= u < _W and 0.0 <= v < _H
            if inside and facing >= _MIN_FACING and (fraction >= _MIN_VISIBLE or (
                    major < 2.0 and _centre_seen(seg, u, v, self.discs[i]))):
                positives.append((u, v, major, minor, angle))
            else:
                ignores.append((u, v, max(major, 2.0) + 2.0))
        return positives, ignores

    def _project(self, points: np.ndarray, cam_pos: np.ndarray, r_wc: np.ndarray):
        x = (points - cam_pos) @ r_wc  # camera frame: x right, y up, looking along -z
        depth = -x[:, 2]
        safe = np.where(np.abs(depth) < 1e-9, 1e-9, depth)
        u = self.K[0, 2] + self.K[0, 0] * x[:, 0] / safe
        v = self.K[1, 2] - self.K[1, 1] * x[:, 1] / safe
        return np.stack([u, v], 1), depth


def _centre_seen(seg: np.ndarray, u: float, v: float, geom: int) -> bool:
    c, r = int(u), int(v)
    return bool(np.any(seg[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2] == geom))


def _yellowish(rng: np.random.Generator) -> tuple[float, float, float]:
    return rng.uniform(0.8, 1.0), rng.uniform(0.6, 0.95), rng.uniform(0.0, 0.3)


def _brownish(rng: np.random.Generator) -> tuple[float, float, float]:
    scale = rng.uniform(0.4, 1.0)
    return 0.3 * scale, rng.uniform(0.12, 0.2) * scale, rng.uniform(0.03, 0.08) * scale


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return (v * math.cos(angle) + np.cross(axis, v) * math.sin(angle)
            + axis * np.dot(axis, v) * (1 - math.cos(angle)))


def _inside_room(p: np.ndarray) -> bool:
    half = _ROOM_HALF - _ROOM_MARGIN
    return abs(p[0]) < half and abs(p[1]) < half and _ROOM_MARGIN < p[2] < 3.0 - _ROOM_MARGIN


def generate(samples: int, seed: int) -> tuple[np.ndarray, list[list[tuple]], list[list[tuple]]]:
    """``samples`` frames (N, H, W, 3) uint8 with their positives and ignores."""
    rng = np.random.default_rng(seed)
    sc = DatasetScene()
    images = np.empty((samples, _H, _W, 3), np.uint8)
    positives, ignores = [], []
    try:
        for n in range(samples):
            images[n], pos, ign = sc.sample(rng)
            positives.append(pos)
            ignores.append(ign)
    finally:
        sc.close()
    return images, positives, ignores


# ---------------------------------------------------------------- targets and losses
_CELL_U = (np.arange(_GRID[1]) + 0.5) * STRIDE
_CELL_V = (np.arange(_GRID[0]) + 0.5) * STRIDE


def build_targets(positives: list[tuple], ignores: list[tuple], flip: bool) -> np.ndarray:
    """Target maps (9, 30, 40): heat, heat weight, offset u/v, log major, ratio, cos2a, sin2a, reg weight."""
    t = np.zeros((9, *_GRID), np.float32)
    t[1] = 1.0
    du, dv = _CELL_U[None, :], _CELL_V[:, None]
    for u, v, reach in ignores:
        u = _W - u if flip else u
        t[1][(du - u) ** 2 + (dv - v) ** 2 <= reach ** 2] = 0.0
    for u, v, major, minor, angle in positives:
        if flip:
            u, angle = _W - u, math.pi - angle
        sigma = max(2.0, major / 3.0)
        heat = np.exp(-((du - u) ** 2 + (dv - v) ** 2) / (2 * sigma * sigma))
        row, col = min(int(v // STRIDE), _GRID[0] - 1), min(int(u // STRIDE), _GRID[1] - 1)
        heat[row, col] = 1.0
        t[0] = np.maximum(t[0], heat)
        t[1][(du - u) ** 2 + (dv - v) ** 2 <= (major + 2.0) ** 2] = 1.0
        for r in range(max(row - 1, 0), min(row + 2, _GRID[0])):  # the 3 x 3 cells a peak may land on
            for c in range(max(col - 1, 0), min(col + 2, _GRID[1])):
                weight = 1.0 if (r, c) == (row, col) else 0.5
                if t[8, r, c] > weight:
                    continue
                t[2:9, r, c] = (u / STRIDE - c, v / STRIDE - r, math.log(max(major, 0.5)),
                                min(minor / max(major, 1e-6), 1.0), math.cos(2 * angle), math.sin(2 * angle),
                                weight)
    return t


def center_net_loss(out: torch.Tensor, t: torch.Tensor) -> tuple[torch.Tensor, dict[str, float]]:
    """CenterNet losses of outputs (N, 7, 30, 40) against targets (N, 9, 30, 40)."""
    heat, weight = t[:, 0], t[:, 1]
    p = torch.sigmoid(out[:, 0]).clamp(1e-4, 1 - 1e-4)
    peak = (heat >= 1.0).float()
    positive = -torch.log(p) * (1 - p) ** 2 * peak
    negative = -torch.log(1 - p) * p ** 2 * (1 - heat) ** 4 * (1 - peak) * weight
    n_pos = peak.sum().clamp(min=1.0)
    focal = (positive.sum() + negative.sum()) / n_pos
    reg_w = t[:, 8]
    n_reg = reg_w.sum().clamp(min=1.0)
    offset = ((out[:, 1:3] - t[:, 2:4]).abs().sum(1) * reg_w).sum() / n_reg
    size = ((out[:, 3] - t[:, 4]).abs() * reg_w).sum() / n_reg
    ratio = (nn.functional.binary_cross_entropy_with_logits(out[:, 4], t[:, 5], reduction="none")
             * reg_w).sum() / n_reg
    angle_w = reg_w * (4.0 * (1.0 - t[:, 5])).clamp(0.0, 1.0)
    angle = ((out[:, 5:7] - t[:, 6:8]).abs().sum(1) * angle_w).sum() / angle_w.sum().clamp(min=1.0)
    total = focal + offset + size + 0.5 * ratio + 0.2 * angle
    return total, dict(focal=focal.item(), offset=offset.item(), size=size.item(), ratio=ratio.item(),
                       angle=angle.item())


def _jitter(x: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Per-image gain and per-channel tint, then pixel noise (x in 0-255)."""
    n = x.shape[0]
    gain = 0.75 + 0.5 * torch.rand(n, 1, 1, 1, generator=gen)
    tint = 0.92 + 0.16 * torch.rand(n, 3, 1, 1, generator=gen)
    noise = torch.randn(x.shape, generator=gen) * (4.0 * torch.rand(n, 1, 1, 1, generator=gen))
    return (x * gain * tint + noise).clamp(0.0, 255.0)


# ---------------------------------------------------------------- evaluation
def evaluate(net: nn.Module, images: np.ndarray, positives: list[list[tuple]], ignores: list[list[tuple]],
             threshold: float = 0.5) -> dict:
    """Precision, recall and centre/radius errors of the decoded detections on labelled frames.

    A detection matches a positive within max(3 px, its radius); one that matches no
    positive but lies on an ignored (partly visible) disc counts as ``on_ignored``, not as fp.
    """
    from skygrip_agents.perception import decode

    tp = fp = fn = on_ignored = 0
    centre_err, radius_err = [], []
    net.eval()
    with torch.inference_mode():
        for start in range(0, len(images), 64):
            x = torch.from_numpy(images[start:start + 64]).permute(0, 3, 1, 2).float()
            maps = net(x).numpy()
            for k, out in enumerate(maps):
                truth = list(positives[start + k])
                for u, v, _, major, _, _ in decode(out, threshold, 8):
                    dist = [math.hypot(u - g[0], v - g[1]) for g in truth]
                    best = int(np.argmin(dist)) if dist else -1
                    if best >= 0 and dist[best] <= max(3.0, truth[best][2]):
                        tp += 1
                        centre_err.append(dist[best])
                        radius_err.append(abs(major - truth[best][2]) / truth[best][2])
                        truth.pop(best)
                    elif any(math.hypot(u - g[0], v - g[1]) <= g[2] for g in ignores[start + k]):
                        on_ignored += 1
                    else:
                        fp += 1
                fn += len(truth)
    return dict(precision=tp / max(tp + fp, 1), recall=tp / max(tp + fn, 1), fp=fp, fn=fn,
                on_ignored=on_ignored,
                centre_err_median_px=float(np.median(centre_err)) if centre_err else math.nan,
                centre_err_p90_px=float(np.percentile(centre_err, 90)) if centre_err else math.nan,
                radius_rel_err_median=float(np.median(radius_err)) if radius_err else math.nan)


# ---------------------------------------------------------------- training
def train(images: np.ndarray, positives, ignores, epochs: int, batch_size: int, lr: float,
          seed: int, log_every: int = 20) -> CenterNet:
    gen = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed + 1)
    net = CenterNet(batch_norm=True).to(memory_format=torch.channels_last)
    with torch.no_grad():
        net.head.bias.zero_()
        net.head.bias[0] = -2.19  # prior score 0.1 (CenterNet)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    steps_per_epoch = math.ceil(len(images) / batch_size)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=epochs * steps_per_epoch,
                                                pct_start=0.15)
    step = 0
    t0 = time.perf_counter()
    for epoch in range(epochs):
        net.train()
        order = rng.permutation(len(images))
        sums: dict[str, float] = {}
        for b in range(steps_per_epoch):
            idx = order[b * batch_size:(b + 1) * batch_size]
            flips = rng.random(len(idx)) < 0.5
            batch = images[idx]
            batch = np.where(flips[:, None, None, None], batch[:, :, ::-1], batch)
            x = torch.from_numpy(np.ascontiguousarray(batch)).permute(0, 3, 1, 2).float()
            x = _jitter(x, gen).contiguous(memory_format=torch.channels_last)
            t = torch.from_numpy(np.stack([build_targets(positives[i], ignores[i], f)
                                           for i, f in zip(idx, flips, strict=True)]))
            loss, parts = center_net_loss(net(x), t)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(net.parameters(), 5.0)
            opt.step()
            sched.step()
            step += 1
            for k, v in {"loss": loss.item(), **parts}.items():
                sums[k] = sums.get(k, 0.0) + v
            if step % log_every == 0:
                print(f"  step {step}/{epochs * steps_per_epoch} loss {loss.item():.3f} "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)
        means = " ".join(f"{k} {v / steps_per_epoch:.3f}" for k, v in sums.items())
        print(f"epoch {epoch + 1}/{epochs}: {means} ({time.perf_counter() - t0:.0f} s)", flush=True)
    return net.eval()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=6000, help="frames to render (default 6000)")
    parser.add_argument("--epochs", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batch-size", type=int, default=32)
    parser.add_argument("--lr", type=float, default=3e-3)
    parser.add_argument("--val-fraction", type=float, default=0.1)
    parser.add_argument("--threads", type=int, default=2, help="torch CPU threads (default 2)")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1]
                                             / "skygrip_agents" / "perception" / "weights" / "center_net.pt"))
    args = parser.parse_args(argv)
    if args.samples < 10 or args.epochs < 1 or not 0.0 < args.val_fraction < 0.5:
        parser.error("need --samples >= 10, --epochs >= 1 and 0 < --val-fraction < 0.5")
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    torch.use_deterministic_algorithms(True)

    t0 = time.perf_counter()
    images, positives, ignores = generate(args.samples, args.seed)
    n_pos = sum(len(p) for p in positives)
    empty = sum(not p for p in positives)
    print(f"rendered {len(images)} frames in {time.perf_counter() - t0:.0f} s: {n_pos} labelled discs, "
          f"{sum(len(i) for i in ignores)} ignored (partly visible), {empty} frames without a disc",
          flush=True)
    n_val = max(1, int(round(args.val_fraction * len(images))))
    train_slice, val_slice = slice(0, len(images) - n_val), slice(len(images) - n_val, None)

    t1 = time.perf_counter()
    net = train(images[train_slice], positives[train_slice], ignores[train_slice], args.epochs,
                args.batch_size, args.lr, args.seed)
    print(f"trained in {time.perf_counter() - t1:.0f} s")
    folded = fold_batch_norm(net)
    scores = {}
    for name, part in (("train", train_slice), ("val", val_slice)):
        metrics = scores[name] = evaluate(folded, images[part], positives[part], ignores[part])
        print(f"{name}: " + " ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                                     for k, v in metrics.items()))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.save({k: v.half() for k, v in folded.state_dict().items()}, out)
    record = {"training": provenance(wall_seconds=time.perf_counter() - t0),
              "settings": {k: v for k, v in vars(args).items() if k != "out"},
              "metrics": {name: {k: (float(v) if isinstance(v, float) else v) for k, v in m.items()}
                          for name, m in scores.items()},
              "files": {out.name: sha256(out)}}
    out.with_name("provenance.yml").write_text(yaml.safe_dump(record, sort_keys=False))
    assert NUM_OUTPUTS == folded.head.out_channels
    print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KiB) in {time.perf_counter() - t0:.0f} s total")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
