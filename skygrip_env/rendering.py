"""Offscreen RGB-D rendering: colour and metric depth read from one render pass.

``MUJOCO_GL`` must be chosen before mujoco is imported; :func:`ensure_gl_backend`
sets ``egl`` (headless, works on the CPU through Mesa) unless the user set one.
The GL context is created lazily on first use, so envs can be built in a parent
process and rendered in vector-env workers.
"""

from __future__ import annotations

import os


def ensure_gl_backend() -> None:
    """Default ``MUJOCO_GL`` to ``egl`` when the user has not chosen a backend."""
    os.environ.setdefault("MUJOCO_GL", "egl")


ensure_gl_backend()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from skygrip_env.errors import SkyGripError  # noqa: E402

# Mesa's EGL hangs forever in a child forked from a process that had a GL context
# (gym.make_vec(..., vectorization_mode="async") forks by default). A fork is
# detected here, so the child raises a clear error instead of hanging.
_GL_STARTED_IN: int | None = None  # pid of the process that made a GL context


class ForkedAfterRenderingError(SkyGripError, RuntimeError):
    """Rendering in a process forked from one that had already rendered (Mesa's EGL would hang)."""


def _check_not_forked_after_rendering() -> None:
    global _GL_STARTED_IN
    pid = os.getpid()
    if _GL_STARTED_IN is not None and _GL_STARTED_IN != pid and \
            os.environ.get("MUJOCO_GL", "egl") == "egl":
        raise ForkedAfterRenderingError(
            "this process was forked from one that had already rendered with EGL, where a new GL "
            "context hangs; start vector-env workers with 'spawn' or 'forkserver': "
            "gym.make_vec(..., vectorization_mode='async', vector_kwargs={'context': 'spawn'})")
    _GL_STARTED_IN = pid


class Renderer:
    """Renders one camera to RGB (uint8 H x W x 3) and metric depth (float32 H x W).

    Args:
        model: the compiled model (its ``vis.global.offwidth/offheight`` bound the size).
        width, height: image size in pixels.
        camera: camera name or id, or -1 for a free camera.
        geom_groups: which geom groups are drawn (others are hidden).
        shadows: draw shadows (slow on the CPU: off for observation cameras).
        multisample: 4x MSAA (``model.vis.quality.offsamples``); on Mesa's
            llvmpipe it more than doubles the cost of a frame.
        reflections: draw mirror reflections of reflective planes (the whole
            scene is drawn a second time).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int,
        height: int,
        camera: str | int,
        geom_groups: tuple[int, ...] = (0, 1, 2),
        shadows: bool = False,
        multisample: bool = True,
        reflections: bool = True,
    ) -> None:
        self._model = model
        self.width, self.height = width, height
        self._camera_id = camera if isinstance(camera, int) else model.camera(camera).id
        self._groups = geom_groups
        self._shadows = shadows
        self._multisample = multisample
        self._reflections = reflections
        self._context = None
        extent = model.stat.extent
        self._near = model.vis.map.znear * extent
        self._far = model.vis.map.zfar * extent

    def _init_gl(self) -> None:
        _check_not_forked_after_rendering()
        self._gl = mujoco.GLContext(self.width, self.height)
        self._gl.make_current()
        quality = self._model.vis.quality
        samples = quality.offsamples
        if not self._multisample:
            # The context reads offsamples when it is made; the model is shared, so restore it.
            quality.offsamples = 0
        try:
            self._context = mujoco.MjrContext(self._model, mujoco.mjtFontScale.mjFONTSCALE_150)
        finally:
            quality.offsamples = samples
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(self._model, maxgeom=1000)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(self._shadows)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = int(self._reflections)
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        for g in self._groups:
            self._option.geomgroup[g] = 1
        self._option.sitegroup[:] = 0
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = self._camera_id
        self._viewport = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._zbuf = np.empty((self.height, self.width), dtype=np.float32)

    def render(self, data: mujoco.MjData, depth: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Return fresh arrays (rgb, depth_m) of one render; depth is None if not asked."""
        if self._context is None:
            self._init_gl()
        self._gl.make_current()
        mujoco.mjv_updateScene(self._model, data, self._option, None, self._cam,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        mujoco.mjr_render(self._viewport, self._scene, self._context)
        mujoco.mjr_readPixels(self._rgb, self._zbuf if depth else None, self._viewport, self._context)
        rgb = np.flipud(self._rgb).copy()
        if not depth:
            return rgb, None
        # OpenGL depth buffer -> metric distance along the optical axis.
        near, far = self._near, self._far
        z = np.flipud(self._zbuf)
        metric = (near / (1.0 - z * (1.0 - near / far))).astype(np.float32)
        return rgb, metric

    def close(self) -> None:
        if self._context is not None:
            self._context.free()
            self._gl.free()
            self._context = None
