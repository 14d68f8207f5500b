"""Where a figure came from: the command, the code, the packages and the machine that made it.

Every result file the suite publishes (``results/*.json``: evaluate.py's summaries, the
benchmarks' tables) carries :func:`provenance` under the key ``"provenance"``, so a reader
of one figure can find the commit and the command that made it and run that command again
(:func:`with_provenance`). A training run records the same in its ``provenance.yml``, and a
shipped policy's ``provenance.yml`` adds the sha256 of each of its files
(:func:`file_hashes`; ``scripts/ship_policy.py`` writes it, ``tests/test_ship_policy.py``
checks the shipped ones).
"""

from __future__ import annotations

import datetime
import hashlib
import os
import platform
import shlex
import subprocess
import sys
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

from skygrip_agents.common.files import write_json

__all__ = ["PACKAGES", "cpu_model", "file_hashes", "git_state", "provenance", "sha256", "with_provenance",
           "write_result"]

#: the distributions whose versions a result records (those not installed are left out).
PACKAGES = ("skygrip", "mujoco", "numpy", "gymnasium", "stable-baselines3", "torch", "numba", "minari")

_ROOT = Path(__file__).resolve().parents[2]  # the checkout holding the package (when run from one)


def git_state(root: Path | None = None) -> dict[str, Any]:
    """``{"commit": sha or None, "dirty": bool or None}`` of the checkout at ``root`` (default:
    the one this package runs from); None where there is no git or no repository."""
    root = Path(root) if root is not None else _ROOT
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                                capture_output=True, text=True, timeout=10, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit, "dirty": bool(status.strip())}


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what :mod:`platform` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _versions(names: Iterable[str]) -> dict[str, str]:
    found = {}
    for name in names:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return found


def provenance(*, seeds: Mapping[str, Any] | None = None, wall_seconds: float | None = None,
               argv: list[str] | None = None, root: Path | None = None) -> dict[str, Any]:
    """The record of one run: the command line (``argv``, default ``sys.argv``), the git
    commit and whether tracked files differed from it, the package versions, Python, the CPU
    model and core count, the date (UTC), and, where given, the seeds and the wall time."""
    argv = list(sys.argv if argv is None else argv)
    if argv and argv[0].endswith(".py"):
        argv[0] = os.path.relpath(argv[0], root or _ROOT) if os.path.isabs(argv[0]) else argv[0]
    record: dict[str, Any] = {
        "command": shlex.join(["python", *argv]) if argv and argv[0].endswith(".py") else shlex.join(argv),
        "git": git_state(root),
        "packages": _versions(PACKAGES),
        "python": platform.python_version(),
        "machine": {"cpu": cpu_model(), "cores": os.cpu_count(), "system": platform.system()},
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    if seeds is not None:
        record["seeds"] = dict(seeds)
    if wall_seconds is not None:
        record["wall_seconds"] = round(float(wall_seconds), 1)
    return record


def with_provenance(result: Mapping[str, Any], **kwargs: Any) -> dict[str, Any]:
    """``result`` with :func:`provenance` (``kwargs`` are its arguments) under ``"provenance"``."""
    return {**result, "provenance": provenance(**kwargs)}


def sha256(path: Path) -> str:
    """The sha256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_hashes(folder: Path, skip: Iterable[str] = ("provenance.yml",)) -> dict[str, str]:
    """name -> sha256 of every file in ``folder`` (not in sub-folders), sorted, except ``skip``."""
    skip = set(skip)
    return {p.name: sha256(p) for p in sorted(Path(folder).iterdir()) if p.is_file() and p.name not in skip}


def write_result(path: Path, result: Mapping[str, Any], **kwargs: Any) -> Path:
    """Write a result file: ``result`` with its :func:`provenance` (``kwargs`` are its arguments:
    ``seeds``, ``wall_seconds``) as JSON, atomically."""
    return write_json(Path(path), with_provenance(result, **kwargs))
