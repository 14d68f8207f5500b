"""What every command line (skygrip-evaluate, skygrip-train, benchmarks/, scripts/) shares: env
arguments and error handling.

Errors a user can make (a malformed ``--env-kwargs`` pair, a setting the env
rejects, a missing model file) are :class:`skygrip_env.SkyGripError`; inside
:func:`exit_on_error` they end the program with one line, ``error: <message>``,
and exit status 1 instead of a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from typing import Any

import skygrip_env
from skygrip_agents.common.literals import parse_pairs
from skygrip_env import SkyGripError

__all__ = ["ArgumentParser", "add_env_arguments", "exit_on_error", "parse_env_kwargs", "positive_int"]


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors: ``<prog>: error: <message> (see --help)``, exit status 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def parse_env_kwargs(pairs: list[str]) -> dict[str, Any]:
    """``k=v`` pairs to Python values (literal_eval, else the raw string); ConfigError if not ``k=v``."""
    return parse_pairs(pairs, "--env-kwargs")


def add_env_arguments(parser: argparse.ArgumentParser, default_env: str = "SkyGrip-Align-v0") -> None:
    """``--env`` (a registered id) and ``--env-kwargs K=V ...`` (see :func:`parse_env_kwargs`)."""
    parser.add_argument("--env", default=default_env, choices=list(skygrip_env.ENV_IDS))
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V",
                        help="env constructor arguments, e.g. obs_mode=rgbd wind_speed=1.0")


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


@contextlib.contextmanager
def exit_on_error() -> Iterator[None]:
    """Turn a :class:`skygrip_env.SkyGripError` into ``SystemExit("error: <message>")`` (status 1)."""
    try:
        yield
    except SkyGripError as exc:
        raise SystemExit(f"error: {exc}") from None
