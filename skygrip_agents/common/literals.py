"""Settings written on a command line: ``K=V`` pairs read as Python literals.

The one parser of ``--env-kwargs K=V ...`` and of an agent's ``NAME:K=V,K=V`` settings.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from typing import Any

from skygrip_env import ConfigError

__all__ = ["literal_value", "parse_pairs"]


def literal_value(raw: str) -> Any:
    """A command-line value as a Python literal (``0.5``, ``True``, ``(1, 2)``), else the raw string."""
    try:
        return ast.literal_eval(raw)
    except (ValueError, SyntaxError):
        return raw


def parse_pairs(pairs: Iterable[str], what: str) -> dict[str, Any]:
    """``K=V`` strings to ``{K: literal_value(V)}``; ConfigError naming ``what`` for one that is not ``K=V``."""
    values: dict[str, Any] = {}
    for pair in pairs:
        key, sep, raw = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"{what}: {pair!r} is not key=value")
        values[key] = literal_value(raw)
    return values
