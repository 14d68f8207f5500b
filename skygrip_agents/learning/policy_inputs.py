"""What a learned state policy is fed: the observation frame, the fine features, the history and the hold margin.

Four settings of a policy file (a BC / DAgger ``policy.pt``, an SB3 run's ``config.yml``)
change what its network sees, never the env:

* ``obs_frame``: ``"heading"`` reads the state in the heading frame
  (:func:`skygrip_env.to_heading_frame`), as it was trained;
* ``fine_features``: appends :func:`skygrip_env.fine_features` (squashed copies of the last
  centimetres and cm/s, which the metre-scale normalization would hide);
* ``history``: the network also reads the ``history`` observations before the current one
  (each prepared as above, oldest first, the current one last; at an episode's start the
  first observation stands in for the ones not yet seen). Wind, a rotor's loss and a command
  delay show only in how the state moves from step to step, and one observation is a
  snapshot (:func:`stack_history`);
* ``hold_margin`` (m): the hold margin. A policy trained to hold the pollination point holds,
  on average, on it; some of the spread brings the plate onto the petals. Feeding it the
  point moved ``hold_margin`` out along the flower's normal, toward the vehicle, makes it hold
  that much clear, with its weights unchanged (``scripts/ship_policy.py --hold-margin``). The
  success metric still measures the true point.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from skygrip_agents.common.settings import Settings, choice, flag, integer, real, setting
from skygrip_env import OBS_FRAMES, state_layout, to_heading_frame
from skygrip_env import fine_features as add_fine_features

__all__ = ["MAX_HISTORY", "MAX_HOLD_MARGIN", "PolicyInputs", "aim_short", "prepare_states", "stack_history"]

_STATE = state_layout("state")  # the state observation's fields

#: m, the largest ``hold_margin`` a policy may carry (the success ball's radius is 5 cm).
MAX_HOLD_MARGIN = 0.05

#: the most past observations a policy may read (``history``).
MAX_HISTORY = 16


@dataclass(frozen=True)
class PolicyInputs(Settings):
    """A learned state policy's input settings (see the module docstring)."""

    obs_frame: str = setting("world", choice(OBS_FRAMES), "the frame of the state the network reads")
    fine_features: bool = setting(False, flag(), "append skygrip_env.fine_features to the state")
    hold_margin: float = setting(0.0, real(0.0, MAX_HOLD_MARGIN), "m, the target fed to the network moved "
                                                                  "this far out along the flower's normal")
    history: int = setting(0, integer(0, MAX_HISTORY), "past observations the network reads beside the "
                                                       "current one")

    @classmethod
    def of(cls, record: Mapping[str, Any]) -> PolicyInputs:
        """The input settings in a policy's settings record (other keys ignored; absent ones default)."""
        return cls.from_mapping({k: record[k] for k in cls.field_names() if k in record})


def aim_short(obs: np.ndarray, margin: float) -> np.ndarray:
    """A state observation whose target is moved ``margin`` (m) out along the flower's facing
    normal, toward the vehicle: the point a policy fed it is asked to hold."""
    moved = np.array(obs, dtype=np.float32, copy=True)
    moved[..., _STATE.target_rel] += margin * moved[..., _STATE.target_normal]
    return moved


def stack_history(episode: np.ndarray, history: int) -> np.ndarray:
    """One episode's (T, 32) state observations as (T, history + 1, 32): row ``t`` holds the
    observations ``t - history`` .. ``t`` (oldest first), the first observation repeated where
    the episode had not started yet. ``history=0`` gives (T, 1, 32)."""
    episode = np.asarray(episode, dtype=np.float32)
    if episode.ndim != 2:
        raise ValueError(f"stack_history: an episode is (T, D) observations, got shape {episode.shape}")
    steps = np.arange(len(episode))[:, None] + np.arange(-history, 1)[None, :]
    return episode[np.maximum(steps, 0)]


def prepare_states(states: np.ndarray, obs_frame: str, fine_features: bool = False) -> np.ndarray:
    """A state policy's input: the (N, 32) state vectors in ``obs_frame``, and with ``fine_features``
    the squashed copies of :func:`skygrip_env.fine_features` appended (``tanh(target_rel / 0.1 m)``,
    ``tanh(uav_vel / 0.2 m/s)``: on Approach the normalization's scale is metres, and the
    last centimetres that decide the hold would be a few hundredths of a standard deviation).

    (N, K, 32) stacks (:func:`stack_history`) are prepared frame by frame and flattened to
    (N, K * D), oldest frame first."""
    states = np.asarray(states, dtype=np.float32)
    if states.ndim == 3:
        n, k, d = states.shape
        return prepare_states(states.reshape(n * k, d), obs_frame, fine_features).reshape(n, -1)
    if obs_frame == "heading":
        states = np.stack([to_heading_frame(s, "state") for s in states])
    return add_fine_features(states) if fine_features else states
