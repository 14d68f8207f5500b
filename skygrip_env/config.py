"""The env's constructor arguments as one table: default, allowed values, description, validation.

Change a default or a range here: :class:`~skygrip_env.SkyGripEnv` validates its
arguments against this table, and each task's docstring prints its rows.
Arguments whose default is ``None`` in the signature take the task's value from
``task_defaults`` (e.g. Hover has no mean wind); their rows show it.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from skygrip_env.errors import ConfigError, check_bool, check_choice, check_int, check_range
from skygrip_env.fault_randomization import check_randomize_faults

OBS_MODES = ("state", "rgbd", "goal")
ACTION_MODES = ("rates", "velocity", "motors")
REWARD_TYPES = ("dense", "sparse")
RENDER_MODES = ("rgb_array", "depth_array")
MAX_FLOWERS = 4

HOVER_TARGET = np.array([0.0, 0.0, 1.3])  # m, fixed end-effector point of the Hover task
HOVER_NORMAL = np.array([-1.0, 0.0, 0.0])  # its documented facing normal (world)

#: Defaults of the task-dependent arguments (signature default None); tasks override them.
TASK_DEFAULTS: dict[str, Any] = {
    "wind_speed": 0.5, "gust_std": 0.25, "hold_time": 1.0,
    "depth_noise_std": 0.002, "depth_missing_prob": 0.01,
}


@dataclass(frozen=True)
class Parameter:
    """One constructor argument: its default, what is allowed, and its check."""

    name: str
    default: Any
    allowed: str
    description: str
    check: Callable[[str, Any], Any]


def _choice(choices):
    return lambda name, value: check_choice(name, value, choices)


def _range(low, high):
    return lambda name, value: check_range(name, value, low, high)


def _int(low, high):
    return lambda name, value: check_int(name, value, low, high)


def _numbers(ranges):
    """A sequence with one number per ``(low, high)`` range."""
    def check(name, value):
        try:
            values = tuple(value)
        except TypeError:
            raise ConfigError(f"{name}={value!r} must be {len(ranges)} numbers") from None
        if len(values) != len(ranges):
            raise ConfigError(f"{name}={value!r} must be {len(ranges)} numbers, got {len(values)}")
        return tuple(check_range(f"{name}[{i}]", v, lo, hi) for i, (v, (lo, hi)) in
                     enumerate(zip(values, ranges, strict=True)))
    return check


_P = Parameter
PARAMETERS: tuple[Parameter, ...] = (
    _P("obs_mode", "state", '"state", "rgbd", "goal"', "observation type", _choice(OBS_MODES)),
    _P("action_mode", "rates", '"rates", "velocity", "motors"', "control interface", _choice(ACTION_MODES)),
    _P("reward_type", "dense", '"dense", "sparse"', "reward", _choice(REWARD_TYPES)),
    _P("render_mode", None, 'None, "rgb_array", "depth_array"', "chase camera; depth metric",
       _choice((None, *RENDER_MODES))),
    _P("physics_rate", 500.0, "100-2000 Hz", "physics and inner-loop rate", _range(100.0, 2000.0)),
    _P("control_rate", 50.0, "5 Hz-physics_rate, divides it", "agent rate", _range(5.0, 2000.0)),
    _P("image_width", 160, "16-1920 px", "arm camera", _int(16, 1920)),
    _P("image_height", 120, "16-1920 px", "arm camera", _int(16, 1920)),
    _P("render_width", 320, "16-1920 px", "chase camera", _int(16, 1920)),
    _P("render_height", 240, "16-1920 px", "chase camera", _int(16, 1920)),
    _P("render_shadows", False, "bool", "shadows in render() (slow on CPU)", check_bool),
    _P("num_flowers", 1, f"1-{MAX_FLOWERS}", "flower 0 is the target; others distract", _int(1, MAX_FLOWERS)),
    _P("standoff", 0.04, "0-0.3 m", "target = pollination point + standoff * normal", _range(0.0, 0.3)),
    _P("success_threshold", 0.05, "0.001-1 m", "end-effector error for success", _range(0.001, 1.0)),
    _P("hold_time", None, "0-60 s", "time within threshold for episode success", _range(0.0, 60.0)),
    _P("clearance_reward", 0.0, "0-10", "weight of the dense reward's clearance barrier (0: off)",
       _range(0.0, 10.0)),
    _P("facing_reward", 0.0, "0-10", "weight of the dense reward's facing term (0: off)",
       _range(0.0, 10.0)),
    _P("approach_reward", 0.0, "0-10", "weight of the dense reward's long-range approach term (0: off)",
       _range(0.0, 10.0)),
    _P("closing_reward", 0.0, "0-100", "weight of the dense reward's closing-speed barrier (0: off)",
       _range(0.0, 100.0)),
    _P("terminate_on_success", True, "bool", "end the episode when the hold completes", check_bool),
    _P("start_spread", 1.0, "0-1", "width of the start distribution (1: the task's; 0: at the target; "
       "a curriculum's handle, set_start_spread)", _range(0.0, 1.0)),
    _P("wind_speed", None, "0-5 m/s", "mean wind, random horizontal heading", _range(0.0, 5.0)),
    _P("gust_std", None, "0-3 m/s", "Ornstein-Uhlenbeck gust std", _range(0.0, 3.0)),
    _P("gust_time_constant", 1.0, "0.05-60 s", "gust correlation time", _range(0.05, 60.0)),
    _P("state_noise_std", 0.0, "0-0.5", "state noise (m; x2 velocity, x5 rates, ...)", _range(0.0, 0.5)),
    _P("depth_noise_std", None, "0-0.1", "depth noise std at 1 m (grows with z^2)", _range(0.0, 0.1)),
    _P("depth_missing_prob", None, "0-0.9", "fraction of missing depth pixels", _range(0.0, 0.9)),
    _P("rotor_efficiency", (1.0, 1.0, 1.0, 1.0), "4 values, 0.3-1 each",
       "thrust multiplier per rotor (loss of effectiveness)", _numbers([(0.3, 1.0)] * 4)),
    _P("rotor_fault_time", 0.0, "0-60 s", "time at which rotor_efficiency takes effect", _range(0.0, 60.0)),
    _P("action_latency", 0.0, "0-0.2 s", "command transport delay (rounded to the agent period)",
       _range(0.0, 0.2)),
    _P("mass_scale", 1.0, "0.5-2", "airframe mass and inertia multiplier", _range(0.5, 2.0)),
    _P("camera_blackout", 0.0, "0-5 s", "one window per episode: black RGB, no depth", _range(0.0, 5.0)),
    _P("camera_pose_error", (0.0, 0.0), "(0-0.05 m, 0-5 deg)", "per-episode camera mount error std",
       _numbers([(0.0, 0.05), (0.0, 5.0)])),
    _P("image_noise_std", 0.0, "0-30", "RGB noise std (0-255) + motion blur", _range(0.0, 30.0)),
    _P("randomize_faults", False, "bool or mapping", "a fault set drawn per episode (wind, latency, mass, "
       "rotor, camera; see fault_randomization)", check_randomize_faults),
)
NAMES = tuple(p.name for p in PARAMETERS)


def check_unknown(unknown: dict[str, Any]) -> None:
    """Raise ConfigError for the first unknown argument, with a "did you mean" hint."""
    if not unknown:
        return
    name = next(iter(unknown))
    close = difflib.get_close_matches(name, NAMES, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ConfigError(f"unknown parameter {name!r}{hint}; valid parameters: {sorted(NAMES)}")


def resolve(args: dict[str, Any], task_defaults: dict[str, Any]) -> dict[str, Any]:
    """Validated arguments: ``None`` placeholders take ``task_defaults``; raises ConfigError."""
    resolved = {name: task_defaults.get(name) if args[name] is None and name in task_defaults else args[name]
                for name in NAMES}
    for p in PARAMETERS:
        p.check(p.name, resolved[p.name])
    physics = float(resolved["physics_rate"])
    control = check_range("control_rate", resolved["control_rate"], 5.0, physics)
    ratio = physics / control
    if abs(ratio - round(ratio)) > 1e-9:
        raise ConfigError(f"physics_rate={physics} must be an integer multiple of control_rate={control}")
    return resolved


def arguments_table(task_defaults: dict[str, Any]) -> str:
    """The docstring's Arguments table (Markdown), with the task's defaults."""
    rows = [("parameter", "default", "allowed", "description")]
    for p in PARAMETERS:
        default = task_defaults.get(p.name, p.default) if p.default is None else p.default
        rows.append((p.name, repr(default).replace("'", '"'), p.allowed, p.description))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = []
    for k, row in enumerate(rows):
        cells = " | ".join(c.ljust(w) for c, w in zip(row[:3], widths, strict=True))
        lines.append(f"| {cells} | {row[3]} |")
        if k == 0:
            lines.append("|" + "|".join("-" * (w + 2) for w in widths) + "|-------------|")
    return "\n".join("    " + line for line in lines)
