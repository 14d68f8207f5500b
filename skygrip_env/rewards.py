"""Reward terms of the SkyGrip tasks: reward = sum of the terms in ``info["reward_*"]``.

Dense reward (per agent step)::

    reward_distance     +1.0 * (1 - tanh(e / 0.3 m))   e = end-effector error (m)
    reward_precision    +0.5 * exp(-(e / 0.05 m)^2)
    reward_fine         +0.5 * exp(-(e / 0.01 m)^2)       sub-centimetre precision
    reward_approach     +w * (1 - tanh(e / 2 m))          w = the env's ``approach_reward``
                        (default 0: off): a slope out to metres, where the terms above are flat
    reward_action_rate  -0.02 * |a - a_prev|^2          normalized actions
    reward_tilt         -0.1 * (1 - cos tilt)
    reward_clearance    -w * max(0, 1 - c / 0.025 m)^2   c = the plate's clearance to the
                        nearest flower head (its nearest corner); w = the env's
                        ``clearance_reward`` (default 0: off)
    reward_facing       -w * (1 - cos a)                  a = angle between the plate's normal
                        and the direction into the flower (-target_normal); w = the
                        env's ``facing_reward`` (default 0: off)
    reward_closing      -w * max(0, s - 3/s * max(0, c - 0.01 m))^2   s = the vehicle's speed
                        toward the flower (m/s, along -target_normal), c = the plate's
                        clearance as above: closing faster than the clearance left allows
                        (the expert's approach barrier); w = the env's ``closing_reward``
                        (default 0: off)
    reward_failure      -10 on crash, flower contact, leaving the room, non-finite physics
    reward_success      once, when the hold completes: +5, or, when that ends the
                        episode, the goal reward of a perfect hold for the steps left
                        (2.0 + w_approach per step, at least 5)

The goal terms are positive, so ending an episode early (a crash, touching the
flower) always forfeits reward, and the success bonus makes ending it by success
worth at least as much as holding on to the end.

The goal-dependent terms (distance, precision, fine, approach) are what ``compute_reward``
recomputes for relabelled goals; the others it reads from ``info``.
"""

from __future__ import annotations

import numpy as np

# Dense reward weights: reward = sum of the terms in info["reward_*"].
_W_DISTANCE = 1.0  # at zero error, decays with DISTANCE_SCALE
_DISTANCE_SCALE = 0.3  # m
_W_PRECISION = 0.5  # bonus at zero error, decays with PRECISION_SCALE
_PRECISION_SCALE = 0.05  # m
# Why a second, finer bell: under the 5 cm one alone, learned hover policies settled
# at ~2 cm (its slope is small there); this one pays for the last centimetre.
_W_FINE = 0.5
_FINE_SCALE = 0.01  # m
# The approach term's scale: Approach starts 1-4 m out, where 1 - tanh(e / 0.3 m) < 4e-5.
APPROACH_SCALE = 2.0  # m
_W_ACTION_RATE = 0.02  # per squared change of the normalized action
_W_TILT = 0.1  # per (1 - cos tilt)
# The clearance barrier: a soft margin before the plate touches a flower. Contacts of learned
# policies came with the plate's centre 1.5-3.7 cm from the head (a tilted plate's corner
# first). Tried with PPO on Approach at weight 2, it made learning worse (README).
CLEARANCE_MARGIN = 0.025  # m
# The closing barrier: the speed toward the flower a learner may keep is 3/s times the plate's
# clearance beyond 1 cm (the expert's approach barrier). PPO's contacts on Approach were arrivals:
# the plate at 0.3-0.4 m/s toward the flower 10 cm out, through the target into the petals (README).
CLOSING_RATE = 3.0  # 1/s
CLOSING_MARGIN = 0.01  # m
_FAILURE_PENALTY = 10.0
_SUCCESS_BONUS = 5.0

#: The terms that do not depend on the goal (``compute_reward`` reads them from info).
OTHER_TERMS = ("reward_action_rate", "reward_tilt", "reward_clearance", "reward_facing", "reward_closing",
               "reward_failure", "reward_success")


def goal_error(achieved_goal, desired_goal) -> np.ndarray:
    """Distance (m) between goals, in float64 whatever their dtype, over the last axis."""
    diff = np.asarray(achieved_goal, dtype=np.float64) - np.asarray(desired_goal, dtype=np.float64)
    return np.linalg.norm(diff, axis=-1)


def _square(x):
    return x ** 2


def goal_terms(error: np.ndarray, approach: float = 0.0, square=_square) -> dict[str, np.ndarray]:
    """Distance and precision terms for end-effector error(s) ``error`` (m); ``approach`` is the
    weight of ``reward_approach`` (the env's ``approach_reward``). ``square`` squares the scaled
    errors (``x ** 2``: for the env's scalar errors that is C's ``pow(x, 2)``, which numpy's array
    square can differ from in the last bit; the batched env passes the same ``pow``)."""
    return {
        "reward_distance": _W_DISTANCE * (1.0 - np.tanh(error / _DISTANCE_SCALE)),
        "reward_precision": _W_PRECISION * np.exp(-square(error / _PRECISION_SCALE)),
        "reward_fine": _W_FINE * np.exp(-square(error / _FINE_SCALE)),
        "reward_approach": approach * (1.0 - np.tanh(error / APPROACH_SCALE)),
    }


def max_goal_reward(approach: float = 0.0) -> float:
    """Largest goal reward of one step (zero error), ``approach`` the approach term's weight."""
    return _W_DISTANCE + _W_PRECISION + _W_FINE + approach


def success_bonus(steps_left: int | None, approach: float = 0.0) -> float:
    """``reward_success`` when the hold completes; ``steps_left`` if that ends the episode
    (``approach``: the approach term's weight, part of a perfect hold's reward)."""
    if steps_left is None:
        return _SUCCESS_BONUS
    return max(_SUCCESS_BONUS, max_goal_reward(approach) * steps_left)


def clearance_penalty(clearance: float, weight: float) -> float:
    """``reward_clearance`` for the plate's clearance ``clearance`` (m) and weight ``weight``."""
    if weight == 0.0:
        return 0.0
    inside = max(0.0, 1.0 - clearance / CLEARANCE_MARGIN)
    return -weight * inside * inside


def facing_penalty(plate_normal: np.ndarray, target_normal: np.ndarray, weight: float) -> float:
    """``reward_facing``: ``-weight (1 - cos a)``, ``a`` the angle between the plate's outward
    normal ``plate_normal`` and ``-target_normal`` (the flower faces out along its normal).

    A phased array pollinates along its normal, and a plate turned from the flower brings a
    corner nearer it: PPO on Approach held with the body (and so the plate) turned 10-75 deg
    from the flower, the expert within 6 deg (README)."""
    if weight == 0.0:
        return 0.0
    cos = -float(np.dot(plate_normal, target_normal)) / max(
        float(np.linalg.norm(plate_normal) * np.linalg.norm(target_normal)), 1e-12)
    return -weight * (1.0 - cos)


def closing_penalty(speed: float, clearance: float, weight: float) -> float:
    """``reward_closing`` for the speed ``speed`` (m/s) toward the flower at the plate's clearance
    ``clearance`` (m): ``-weight`` times the square of the speed beyond what the clearance allows."""
    if weight == 0.0:
        return 0.0
    excess = max(0.0, speed - CLOSING_RATE * max(0.0, clearance - CLOSING_MARGIN))
    return -weight * excess * excess


def other_terms(action: np.ndarray, prev_action: np.ndarray, tilt: float, failed: bool,
                success_reward: float, clearance: float = 0.0, facing: float = 0.0,
                closing: float = 0.0) -> dict[str, float]:
    """The goal-independent dense terms, keyed as :data:`OTHER_TERMS` (``clearance``, ``facing``,
    ``closing``: the already weighted ``reward_clearance``, ``reward_facing`` and ``reward_closing``)."""
    return {
        "reward_action_rate": -_W_ACTION_RATE * float(np.sum((action - prev_action) ** 2)),
        "reward_tilt": -_W_TILT * tilt,
        "reward_clearance": clearance,
        "reward_facing": facing,
        "reward_closing": closing,
        "reward_failure": -_FAILURE_PENALTY if failed else 0.0,
        "reward_success": success_reward,
    }
