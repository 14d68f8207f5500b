"""Run folders: ``<out>/<algo>/<env>_<n>/`` as train.py writes them, and their checkpoints."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from skygrip_agents.common import provenance

__all__ = ["checkpoints", "latest_checkpoint", "next_run_dir", "write_records"]

_CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip")  # CheckpointCallback's file names


def next_run_dir(out: Path, algo: str, env_id: str) -> Path:
    """Create and return ``out/algo/env_id_<n>`` with the next free ``n``."""
    base = Path(out) / algo
    base.mkdir(parents=True, exist_ok=True)
    suffixes = (p.name.rsplit("_", 1)[1] for p in base.glob(f"{env_id}_*"))
    taken = [int(s) for s in suffixes if s.isdigit()]
    run = base / f"{env_id}_{max(taken, default=0) + 1}"
    run.mkdir()
    return run


def write_records(run: Path, config: dict[str, Any], record: dict[str, Any],
                  timing: dict[str, Any] | None = None) -> None:
    """A run's ``config.yml`` (its settings), ``args.yml`` (the command's arguments), ``timing.yml``
    and ``provenance.yml`` (the command, commit, packages and machine that trained it:
    :func:`skygrip_agents.common.provenance.provenance`)."""
    import yaml  # the train extra

    (run / "config.yml").write_text(yaml.safe_dump(config))
    (run / "args.yml").write_text(yaml.safe_dump({k: str(v) if isinstance(v, Path) else v
                                                  for k, v in record.items()}))
    if timing is not None:
        (run / "timing.yml").write_text(yaml.safe_dump(timing))
    (run / "provenance.yml").write_text(yaml.safe_dump(provenance(), sort_keys=False))


def checkpoints(run: Path) -> list[tuple[int, Path, Path | None]]:
    """``(env steps, checkpoints/rl_model_<N>_steps.zip, its VecNormalize stats or None)`` of a run,
    by step."""
    found = []
    for path in (Path(run) / "checkpoints").glob("rl_model_*_steps.zip"):
        match = _CHECKPOINT.fullmatch(path.name)
        if match:
            steps = int(match.group(1))
            stats = path.with_name(f"rl_model_vecnormalize_{steps}_steps.pkl")
            found.append((steps, path, stats if stats.is_file() else None))
    return sorted(found, key=lambda item: item[0])


def latest_checkpoint(run: Path) -> tuple[Path | None, Path | None]:
    """(newest ``checkpoints/rl_model_<N>_steps.zip``, its VecNormalize stats or None)."""
    found = checkpoints(run)
    return found[-1][1:] if found else (None, None)
