"""Observation layout and bounds of the SkyGrip state vector.

State observation (float32), in this order::

    name            size  frame / unit
    uav_pos           3   world, m
    uav_quat          4   world, wxyz
    uav_vel           3   world, m/s
    uav_rate          3   body FLU, rad/s
    arm_q             2   rad
    arm_qvel          2   rad/s
    ee_pos            3   world, m
    prev_action       A   normalized [-1, 1] (A = 6 for every action mode)
    target_rel        3   world, m, target - ee_pos   (state mode only)
    target_normal     3   world, unit, flower facing  (state and goal modes)

``obs_mode="rgbd"`` drops the last two fields (the target must be perceived);
``obs_mode="goal"`` drops ``target_rel`` and moves the goal to
``achieved_goal`` (= ee_pos) / ``desired_goal`` (= target_pos).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from skygrip_env.errors import ConfigError

ACTION_DIM = 6
ROOM_HALF = 3.0  # m
ROOM_HEIGHT = 3.0  # m

_BOUNDS = {
    "uav_pos": ([-ROOM_HALF - 0.5] * 2 + [-0.5], [ROOM_HALF + 0.5] * 2 + [ROOM_HEIGHT + 0.5]),
    "uav_quat": ([-1.0] * 4, [1.0] * 4),
    "uav_vel": ([-20.0] * 3, [20.0] * 3),
    "uav_rate": ([-40.0] * 3, [40.0] * 3),
    "arm_q": ([-1.75] * 2, [1.75] * 2),
    "arm_qvel": ([-60.0] * 2, [60.0] * 2),
    "ee_pos": ([-ROOM_HALF - 1.0] * 2 + [-1.0], [ROOM_HALF + 1.0] * 2 + [ROOM_HEIGHT + 1.0]),
    "prev_action": ([-1.0] * ACTION_DIM, [1.0] * ACTION_DIM),
    "target_rel": ([-10.0] * 3, [10.0] * 3),
    "target_normal": ([-1.0] * 3, [1.0] * 3),
}

BASE_FIELDS = ("uav_pos", "uav_quat", "uav_vel", "uav_rate", "arm_q", "arm_qvel", "ee_pos", "prev_action")
FIELDS_BY_MODE = {
    "state": BASE_FIELDS + ("target_rel", "target_normal"),
    "rgbd": BASE_FIELDS,
    "goal": BASE_FIELDS + ("target_normal",),
}


def field_slices(obs_mode: str) -> dict[str, slice]:
    """Index ranges of each named field in the state vector of ``obs_mode``."""
    slices, start = {}, 0
    for name in FIELDS_BY_MODE[obs_mode]:
        size = len(_BOUNDS[name][0])
        slices[name] = slice(start, start + size)
        start += size
    return slices


def state_bounds(obs_mode: str) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of the state vector of ``obs_mode``."""
    names = FIELDS_BY_MODE[obs_mode]
    low = np.concatenate([_BOUNDS[n][0] for n in names]).astype(np.float32)
    high = np.concatenate([_BOUNDS[n][1] for n in names]).astype(np.float32)
    return low, high


@dataclasses.dataclass(frozen=True)
class StateLayout:
    """Named index ranges of the state vector of one ``obs_mode`` (dm_control-style named access).

    ``layout.uav_pos`` is a ``slice`` into the state vector (``state[layout.uav_pos]``);
    a field the mode does not have is ``None`` (``target_rel`` in ``"goal"`` and
    ``"rgbd"``, ``target_normal`` in ``"rgbd"``). ``size`` is the vector's length.
    """

    obs_mode: str
    size: int
    uav_pos: slice
    uav_quat: slice
    uav_vel: slice
    uav_rate: slice
    arm_q: slice
    arm_qvel: slice
    ee_pos: slice
    prev_action: slice
    target_rel: slice | None = None
    target_normal: slice | None = None

    def fields(self) -> dict[str, slice]:
        """The fields this mode has, in vector order."""
        return {name: s for name in FIELDS_BY_MODE[self.obs_mode] if (s := getattr(self, name)) is not None}


@functools.cache
def state_layout(obs_mode: str) -> StateLayout:
    """The :class:`StateLayout` of ``obs_mode`` ("state", "rgbd" or "goal")."""
    if obs_mode not in FIELDS_BY_MODE:
        raise ConfigError(f"obs_mode={obs_mode!r} is not allowed; choose one of {list(FIELDS_BY_MODE)}")
    slices = field_slices(obs_mode)
    return StateLayout(obs_mode=obs_mode, size=max(s.stop for s in slices.values()), **slices)
