"""The project's exceptions: one base class, messages that name what went wrong."""

from __future__ import annotations

from collections.abc import Iterable


class SkyGripError(Exception):
    """Base class of every error SkyGrip raises on purpose."""


class ConfigError(SkyGripError, ValueError):
    """A constructor argument or setting is unknown or out of its allowed range."""


class ActionError(SkyGripError, ValueError):
    """An action has the wrong shape or holds non-finite values."""


def check_range(name: str, value: float, low: float, high: float) -> float:
    """Return ``value`` as float if ``low <= value <= high``, else raise ConfigError."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}={value!r} is not a number; allowed: [{low}, {high}]") from None
    if not (low <= number <= high):  # also rejects NaN
        raise ConfigError(f"{name}={value!r} is out of range; allowed: [{low}, {high}]")
    return number


def check_choice(name: str, value: object, choices: Iterable[object]) -> object:
    """Return ``value`` if it is one of ``choices``, else raise ConfigError listing them."""
    choices = tuple(choices)
    if value not in choices:
        raise ConfigError(f"{name}={value!r} is not allowed; choose one of {list(choices)}")
    return value


def check_int(name: str, value: object, low: int, high: int) -> int:
    """Return ``value`` as int if it is an integer (not a bool) in ``[low, high]``, else raise ConfigError."""
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(f"{name}={value!r} must be an integer in [{low}, {high}]")
    if not low <= int(value) <= high:
        raise ConfigError(f"{name}={value!r} is out of range; allowed: integers in [{low}, {high}]")
    return int(value)


def check_bool(name: str, value: object) -> bool:
    """Return ``value`` if it is True or False (numpy bools too), else raise ConfigError."""
    import numpy as np

    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(f"{name}={value!r} must be True or False")
    return bool(value)
