"""The hold margin: a learned policy fed a target moved out along the flower's facing normal.

A policy trained to hold the pollination point holds, on average, on it; some of the
spread brings the plate onto the petals. Feeding it the point moved ``margin`` (m) out
along the flower's normal, toward the vehicle, makes it hold that much clear, with its
weights unchanged. It is a setting of a shipped policy (``hold_margin`` in a BC /
DAgger / student ``policy.pt`` or in an SB3 run's ``config.yml``; ``scripts/ship_policy.py
--hold-margin``), never of the env: the success metric still measures the true point.
"""

from __future__ import annotations

import numpy as np

from skygrip_env import ConfigError, state_layout

_STATE = state_layout("state")  # the state observation's fields

#: m, the largest ``hold_margin`` a policy may carry (the success ball's radius is 5 cm).
MAX_HOLD_MARGIN = 0.05


def aim_short(obs: np.ndarray, margin: float) -> np.ndarray:
    """A state observation whose target is moved ``margin`` (m) out along the flower's facing
    normal, toward the vehicle: the point a policy fed it is asked to hold."""
    moved = np.array(obs, dtype=np.float32, copy=True)
    moved[..., _STATE.target_rel] += margin * moved[..., _STATE.target_normal]
    return moved


def hold_margin_of(settings: dict) -> float:
    """A policy's ``hold_margin`` (m, 0 if unset): how far out along the flower's facing normal
    the agent moves the target it feeds the network, so the policy holds that much clear."""
    try:
        margin = float(settings.get("hold_margin", 0.0))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"hold_margin={settings.get('hold_margin')!r} must be a number of metres "
                          f"within [0, {MAX_HOLD_MARGIN}]") from exc
    if not 0.0 <= margin <= MAX_HOLD_MARGIN:
        raise ConfigError(f"hold_margin={margin} must be within [0, {MAX_HOLD_MARGIN}] m")
    return margin
