"""The observation: layout and bounds of the state vector, and its assembly from MjData.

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
from typing import TYPE_CHECKING

import numpy as np

from skygrip_env.errors import ConfigError

if TYPE_CHECKING:
    import mujoco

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


#: The most target flowers a mission (SkyGrip-Pollinate-v0) has: its state observation's slots.
MAX_MISSION_FLOWERS = 8


@dataclasses.dataclass(frozen=True)
class MissionLayout:
    """The mission's (SkyGrip-Pollinate-v0) state observation, ``obs_mode="state"``.

    The first :attr:`slots_start` values are the one-flower state vector (:attr:`task`, the
    ``"state"`` layout), its target fields on the *current* target (the nearest flower not
    yet pollinated). Then :attr:`max_flowers` slots of :attr:`slot_size` values, one per
    target flower in the env's order, unused ones zero: ``slot[target_rel]`` target -
    end-effector (world, m), ``slot[target_normal]`` the flower's facing normal (world, unit),
    ``slot[done]`` 1.0 once the flower is pollinated, ``slot[valid]`` 1.0 where the slot
    holds a flower. :meth:`slots` gives the (max_flowers, slot_size) view of an observation.
    """

    task: StateLayout
    max_flowers: int = MAX_MISSION_FLOWERS
    slot_size: int = 8
    target_rel: slice = dataclasses.field(default_factory=lambda: slice(0, 3))
    target_normal: slice = dataclasses.field(default_factory=lambda: slice(3, 6))
    done: int = 6
    valid: int = 7

    @property
    def slots_start(self) -> int:
        """Index of the first slot's first value."""
        return self.task.size

    @property
    def size(self) -> int:
        """The observation's length."""
        return self.task.size + self.max_flowers * self.slot_size

    def slots(self, obs: np.ndarray) -> np.ndarray:
        """The slots of a mission state observation ``obs``: (max_flowers, slot_size)."""
        return np.asarray(obs)[..., self.slots_start:self.size].reshape(
            *np.shape(obs)[:-1], self.max_flowers, self.slot_size)


@functools.cache
def mission_layout(obs_mode: str = "state") -> MissionLayout:
    """The :class:`MissionLayout` of the mission's state observation (``obs_mode="state"`` only: the
    rgbd mission's state is the one-flower ``state_layout("rgbd")``, with no targets in it)."""
    if obs_mode != "state":
        raise ConfigError(f"mission_layout(obs_mode={obs_mode!r}): only obs_mode='state' carries the "
                          "flowers' slots; the rgbd mission's state is state_layout('rgbd')")
    return MissionLayout(task=state_layout("state"))


# State-noise scales per field, multiplied by state_noise_std.
_NOISE_SCALE = {"uav_pos": 1.0, "uav_quat": 0.2, "uav_vel": 2.0, "uav_rate": 5.0,
                "arm_q": 0.2, "arm_qvel": 2.0, "ee_pos": 1.0, "target_rel": 1.0}


class StateObserver:
    """Builds the float32 state vector of ``obs_mode`` from ``MjData`` (with optional noise)."""

    def __init__(self, model: mujoco.MjModel, obs_mode: str, arm_qadr, arm_dadr, noise_std: float) -> None:
        self.obs_mode = obs_mode
        self.slices = field_slices(obs_mode)
        self.low, self.high = state_bounds(obs_mode)
        self.noise_std = float(noise_std)
        nq, nv = model.nq, model.nv
        ee = nq + nv
        # Indices from concat(qpos, qvel, ee, prev_action[, target_rel][, normal]) to the layout.
        index = [*range(0, 7), *range(nq, nq + 6), *arm_qadr, *(nq + j for j in arm_dadr),
                 *range(ee, ee + 3 + ACTION_DIM)]
        rest = ee + 3 + ACTION_DIM
        if obs_mode == "state":
            index += range(rest, rest + 3)
            rest += 3
        if obs_mode in ("state", "goal"):
            index += range(rest, rest + 3)
        self._index = np.array(index, dtype=np.intp)

    def state(self, data: mujoco.MjData, ee: np.ndarray, prev_action: np.ndarray, target_pos: np.ndarray,
              target_normal: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The state vector; ``ee`` is the end-effector position (world)."""
        # Why: one concatenate and one gather instead of eight slices and fancy
        # indices: a few us less per step, the same values.
        parts = [data.qpos, data.qvel, ee, prev_action]
        if self.obs_mode == "state":
            parts.append(target_pos - ee)
        if self.obs_mode in ("state", "goal"):
            parts.append(target_normal)
        state = np.concatenate(parts)[self._index]
        if self.noise_std > 0.0:
            state = self._add_noise(state, rng)
        # np.clip without its Python wrapper (same result, NaN included).
        np.maximum(state, self.low, out=state)
        np.minimum(state, self.high, out=state)
        return state.astype(np.float32)

    def _add_noise(self, state: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        for name, scale in _NOISE_SCALE.items():
            s = self.slices.get(name)
            if s is not None:
                state[s] += rng.normal(0.0, scale * self.noise_std, s.stop - s.start)
        quat = self.slices["uav_quat"]
        state[quat] /= np.linalg.norm(state[quat])
        return state


def privileged_state(obs, info: dict) -> np.ndarray:
    """The ``obs_mode="state"`` vector (32) behind an rgbd or goal observation: for a *teacher*.

    A policy that learns from the camera (``obs_mode="rgbd"``) never sees the target; a
    privileged teacher that labels its steps during training may. This is the documented
    way to read it: the observation's own state (26 values, with whatever state noise the
    env added) followed by ``info["target_pos"] - info["ee_pos"]`` and ``info["target_normal"]``
    (no noise on these two), in the state layout (:func:`state_layout`). With
    ``state_noise_std=0`` it is exactly the vector ``obs_mode="state"`` returns in the same
    physical state. (The two modes' episodes drift apart in the default settings: the
    camera's depth noise draws from the env's RNG, which the gusts share.) Evaluation never
    calls it: a camera-only student is scored on plain rgbd observations.
    """
    if isinstance(obs, dict):
        key = "state" if "state" in obs else "observation"
        if key not in obs:
            raise ConfigError(f"privileged_state: observation keys {sorted(obs)}; expected 'state' (rgbd) "
                              "or 'observation' (goal)")
        state = np.asarray(obs[key], dtype=np.float32)
    else:
        state = np.asarray(obs, dtype=np.float32)
    missing = [k for k in ("target_pos", "ee_pos", "target_normal") if k not in info]
    if missing:
        raise ConfigError(f"privileged_state: info lacks {missing} (pass the info of the same step)")
    layout = state_layout("state")
    base = state_layout("rgbd")
    if state.shape == (layout.size,):  # already a state vector
        return state.copy()
    if state.shape[0] == state_layout("goal").size:  # goal mode: the normal is in it already
        state = state[:base.size]
    if state.shape != (base.size,):
        raise ConfigError(f"privileged_state: state of shape {state.shape}; expected ({base.size},) (rgbd)")
    rel = np.asarray(info["target_pos"], dtype=np.float64) - np.asarray(info["ee_pos"], dtype=np.float64)
    out = np.concatenate([state, rel.astype(np.float32), np.asarray(info["target_normal"], dtype=np.float32)])
    np.clip(out, *state_bounds("state"), out=out)
    return out
