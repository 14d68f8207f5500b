"""The arm's RGB-D camera: one render pass for RGB and metric depth, plus the sensor's depth noise."""

from __future__ import annotations

import mujoco
import numpy as np

from skygrip_env import robot_spec as spec
from skygrip_env import scene
from skygrip_env.rendering import Renderer


class DepthCamera:
    """RealSense-like arm camera: RGB (uint8 H x W x 3) and metric depth (float32 H x W, 0 = no return).

    Depth noise: N(0, ``depth_noise_std`` * z^2) plus missing pixels with
    probability ``depth_missing_prob``; readings outside the sensor range
    [CAMERA_NEAR, CAMERA_FAR] read 0. The GL context is made at the first render.
    """

    def __init__(self, model: mujoco.MjModel, image_size: tuple[int, int], depth_noise_std: float,
                 depth_missing_prob: float) -> None:
        self._model = model
        self.image_size = image_size
        self.depth_noise_std = float(depth_noise_std)
        self.depth_missing_prob = float(depth_missing_prob)
        self._renderer: Renderer | None = None

    @property
    def started(self) -> bool:
        """Whether the GL context exists (it is made lazily, per process)."""
        return self._renderer is not None

    def render(self, data: mujoco.MjData, rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
        """(rgb, depth); ``rng=None`` renders without noise and draws nothing."""
        if self._renderer is None:
            width, height = self.image_size
            # Why no MSAA and no floor reflection: on the CPU (llvmpipe) they cost
            # ~6 of ~10 ms per 160x120 frame; the images differ only at edges and
            # by the floor's 5% reflectance. The chase view (render()) keeps both.
            self._renderer = Renderer(
                self._model, width, height, "quadrotor/arm_camera",
                geom_groups=(0, scene.FLOWER_GEOM_GROUP), shadows=False,
                multisample=False, reflections=False)
        rgb, depth = self._renderer.render(data)
        if rng is not None and self.depth_noise_std > 0.0:
            depth = depth + rng.standard_normal(depth.shape, dtype=np.float32) * (
                np.float32(self.depth_noise_std) * depth * depth)
        invalid = (depth < spec.CAMERA_NEAR) | (depth > spec.CAMERA_FAR)
        if rng is not None and self.depth_missing_prob > 0.0:
            invalid |= rng.random(depth.shape, dtype=np.float32) < self.depth_missing_prob
        depth[invalid] = 0.0
        return rgb, depth

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
        self._renderer = None
