"""What the camera-only student's network sees: the rgbd observation averaged down, and the target it learns.

The image, averaged down to :data:`IMAGE_SIZE` (60 x 80), RGB and depth (over the valid pixels,
divided by :data:`DEPTH_SCALE`) as four channels; the rgbd state in the heading frame; and,
in training, the privileged target (target - EE and the facing normal, heading frame) that
perception regresses (:func:`aux_target`).
"""

from __future__ import annotations

import numpy as np

from skygrip_env import ConfigError, state_layout, to_heading_frame

__all__ = ["AUX", "DEPTH_SCALE", "IMAGE_SIZE", "aux_target", "preprocess"]

#: (height, width) the student's network sees; larger camera images are averaged down to it.
IMAGE_SIZE = (60, 80)
#: m, depth divided by this before the network (0 stays "no return").
DEPTH_SCALE = 2.0
#: The privileged target's part of the state vector: target - EE and the facing normal.
AUX = slice(state_layout("state").target_rel.start, state_layout("state").target_normal.stop)


def preprocess(obs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rgb uint8 (3, 60, 80), depth float16 (1, 60, 80), heading-frame state float32 (26,)) from an
    rgbd observation of any image size that is a whole multiple of 60 x 80 (160 x 120 by default).

    RGB is averaged over each block; depth over the block's valid pixels (0 where none is).
    """
    if not isinstance(obs, dict) or not {"rgb", "depth", "state"} <= set(obs):
        raise ConfigError("the camera-only student reads rgbd observations (obs_mode='rgbd'): "
                          "a dict with 'rgb', 'depth' and 'state'")
    rgb, depth = np.asarray(obs["rgb"]), np.asarray(obs["depth"], dtype=np.float32)
    h, w = IMAGE_SIZE
    if rgb.ndim != 3 or rgb.shape[0] % h or rgb.shape[1] % w or rgb.shape[0] // h != rgb.shape[1] // w:
        raise ConfigError(f"image of {rgb.shape[1]}x{rgb.shape[0]}: the student needs a whole multiple "
                          f"of {w}x{h} (image_size=(160, 120) by default)")
    k = rgb.shape[0] // h
    sums = np.zeros((h, w, 3), np.uint32)  # the blocks' sums: exact, and faster than a float mean
    for i in range(k):
        for j in range(k):
            sums += rgb[i::k, j::k]
    blocks = sums / np.float32(k * k)
    d = depth.reshape(h, k, w, k)
    valid = (d > 0).sum(axis=(1, 3))
    mean_depth = np.where(valid > 0, d.sum(axis=(1, 3)) / np.maximum(valid, 1), 0.0)
    state = to_heading_frame(np.asarray(obs["state"], dtype=np.float32), "rgbd")
    return (np.rint(blocks).astype(np.uint8).transpose(2, 0, 1),
            (mean_depth / DEPTH_SCALE).astype(np.float16)[None], state)


def aux_target(privileged: np.ndarray) -> np.ndarray:
    """The auxiliary head's target: target - EE and the facing normal, heading frame (6,)."""
    return to_heading_frame(privileged, "state")[AUX]


