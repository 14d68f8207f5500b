"""Adapters that let the agents' settings use :mod:`skygrip_env`'s validators.

Every range, integer, flag and choice check in :mod:`skygrip_agents` is one of
``skygrip_env.check_range`` / ``check_int`` / ``check_bool`` / ``check_choice``,
so every message names the parameter, the value and what is allowed. This
module only adapts them:

* :func:`errors_as` re-raises their :class:`~skygrip_env.ConfigError` as a
  component's own subclass (``MPPIConfigError``, ``FSMConfigError``, ``IKError``),
  which callers catch by type;
* :func:`check_real` adds the type test ``check_range`` leaves out: it converts
  with ``float()``, which also takes ``True`` and numeric strings such as ``"0.1"``;
* :func:`above` / :func:`below` and :data:`FINITE` turn open interval ends into
  the closed ones ``check_range`` takes (``(0, inf)`` is ``[above(0), FINITE]``).
"""

from __future__ import annotations

import contextlib
import math
import numbers
import sys
from collections.abc import Iterator

from skygrip_env import ConfigError, check_range

__all__ = ["FINITE", "above", "below", "check_real", "errors_as"]

#: The largest finite float: ``high=FINITE`` admits every finite value and rejects inf.
FINITE = sys.float_info.max


def above(value: float) -> float:
    """The smallest float greater than ``value``: an open lower end ``(value, ...``."""
    return math.nextafter(value, math.inf)


def below(value: float) -> float:
    """The largest float less than ``value``: an open upper end ``..., value)``."""
    return math.nextafter(value, -math.inf)


def check_real(name: str, value: object, low: float, high: float) -> float:
    """``check_range`` for a real number (int or float, not bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name}={value!r} is not a number; allowed: [{low}, {high}]")
    return check_range(name, value, low, high)


@contextlib.contextmanager
def errors_as(error: type[Exception], note: str = "") -> Iterator[None]:
    """Re-raise a :class:`~skygrip_env.ConfigError` from the block as ``error`` (same message).

    ``note`` (e.g. the rule behind a bound that depends on another parameter)
    is appended to the message in parentheses.
    """
    try:
        yield
    except ConfigError as err:
        if isinstance(err, error) and not note:
            raise
        raise error(f"{err} ({note})" if note else str(err)) from None
