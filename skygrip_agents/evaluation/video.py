"""The video of an episode: the frame composer the runner films with, and the mp4 writer.

OpenCV is a dependency of the package; imageio (the ``eval`` extra) is imported when a video is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np

__all__ = ["video_frame", "write_video"]


def video_frame(env: gym.Env, obs=None) -> np.ndarray:
    """Chase camera + the arm camera's RGB and depth side by side (``env`` renders ``rgb_array``).

    The arm camera is rendered without noise, so no RNG is drawn: the episode is unchanged.
    """
    chase = env.render()
    rgb, depth = env.unwrapped.render_camera(noise=False)
    height = chase.shape[0]
    scale = height / rgb.shape[0]
    size = (int(rgb.shape[1] * scale), height)
    rgb = cv2.resize(rgb, size, interpolation=cv2.INTER_NEAREST)
    depth_u8 = (np.clip(depth / 3.0, 0.0, 1.0) * 255).astype(np.uint8)
    depth_rgb = cv2.applyColorMap(cv2.resize(depth_u8, size, interpolation=cv2.INTER_NEAREST),
                                  cv2.COLORMAP_VIRIDIS)[..., ::-1]
    return np.concatenate([chase, rgb, depth_rgb], axis=1)


def write_video(frames: Sequence[np.ndarray], path: Path, fps: float) -> Path:
    """Write ``frames`` as an mp4 at ``path`` (its folder is created)."""
    import imageio  # the eval extra, needed only to write a video

    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimwrite(path, frames, fps=fps, macro_block_size=1)
    return path
