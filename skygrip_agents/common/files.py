"""Files written so that a reader never sees half of one: JSON and text, atomically."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["write_atomic", "write_json"]


def write_json(path: Path, data: Any, indent: int | None = 2) -> Path:
    """Write ``data`` as JSON atomically (:func:`write_atomic`)."""
    return write_atomic(path, json.dumps(data, indent=indent))


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` atomically: a temporary file in the same folder, then ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
