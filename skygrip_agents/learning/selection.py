"""Pick an SB3 run's model on development seeds: its checkpoints and ``best_model.zip``, scored
on the episode metric, success counted for and flower contacts against.

stable-baselines3's ``EvalCallback`` keeps the model of the best mean reward over a few
evaluation episodes (10 in the recipes), which says little about a contact rate of a few
percent: PPO on Approach kept a model that touched the flower in 9% of the report episodes where
a checkpoint of the same run touched in 2% (README). :func:`select_checkpoint` plays every
candidate on the same development seeds (below the report seeds, DESIGN.md) and copies the one
with the highest ``success_rate - flower_contact_rate`` (ties: fewer contacts, then the earlier
candidate) to ``RUN/selected/``, a folder that ``sb3:RUN/selected/best_model.zip``,
``evaluate.py`` and ``scripts/ship_policy.py`` read as a run, with ``selection.json``.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

from skygrip_agents.common.files import write_json
from skygrip_agents.common.seeds import check_development_seeds
from skygrip_agents.evaluation import run_episodes
from skygrip_agents.learning.runs import checkpoints
from skygrip_agents.learning.sb3 import SB3Model
from skygrip_env import ConfigError

__all__ = ["candidates", "select_checkpoint"]

_RUN_FILES = ("config.yml", "args.yml")


def candidates(run: Path) -> list[tuple[str, Path, Path | None]]:
    """``(name, model, statistics)`` of the run's ``best_model.zip`` and of each checkpoint, by step."""
    run = Path(run)
    found: list[tuple[str, Path, Path | None]] = []
    best = run / "best_model.zip"
    if best.is_file():
        stats = run / "vecnormalize.pkl"
        found.append(("best_model", best, stats if stats.is_file() else None))
    found += [(f"checkpoint_{steps}", path, stats) for steps, path, stats in checkpoints(run)]
    return found


def _stage(run: Path, model: Path, stats: Path | None, folder: Path) -> Path:
    """``folder`` as a run folder holding ``model`` as its ``best_model.zip``."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in _RUN_FILES:
        if (run / name).is_file():
            shutil.copyfile(run / name, folder / name)
    shutil.copyfile(model, folder / "best_model.zip")
    if stats is not None:
        shutil.copyfile(stats, folder / "vecnormalize.pkl")
    return folder / "best_model.zip"


def select_checkpoint(run: Path | str, episodes: int = 100, seed: int = 7000, workers: int = 1,
                      env_id: str | None = None, progress: bool = False,
                      env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Score every candidate of ``run`` (a train.py SB3 run folder) on seeds ``seed`` ..
    ``seed + episodes - 1`` of its env (default settings, updated with ``env_kwargs``: e.g. a
    robust recipe's ``randomize_faults``), copy the best to ``RUN/selected/`` and return the
    record written there as ``selection.json``."""
    run = Path(run)
    if not run.is_dir():
        raise ConfigError(f"run {run}: no such folder")
    if episodes < 1:
        raise ConfigError(f"episodes={episodes} must be >= 1")
    check_development_seeds(seed, episodes)
    if env_id is None:
        import yaml  # the train extra

        args = run / "args.yml"
        record = yaml.safe_load(args.read_text()) if args.is_file() else None
        if not isinstance(record, dict) or "env" not in record:
            raise ConfigError(f"run {run}: no env in {args}; pass env_id")
        env_id = str(record["env"])
    found = candidates(run)
    if not found:
        raise ConfigError(f"run {run}: no best_model.zip and no checkpoints/rl_model_*_steps.zip "
                          "to select from")
    scored = []
    with tempfile.TemporaryDirectory(prefix="skygrip-select-") as tmp:
        for name, model, stats in found:
            path = _stage(run, model, stats, Path(tmp) / name)
            player = SB3Model(str(path), name=f"sb3:{path}")
            summary = run_episodes(env_id, player, episodes, seed, env_kwargs or None, workers=workers,
                                   progress=progress).summary()
            success, contact = float(summary["success_rate"]), float(summary["flower_contact_rate"])
            scored.append({"name": name, "model": str(model.relative_to(run)), "success_rate": success,
                           "flower_contact_rate": contact, "score": success - contact,
                           "ee_error_final_median_m": summary["ee_error_final_median_m"]})
    order = sorted(range(len(scored)),
                   key=lambda i: (-scored[i]["score"], scored[i]["flower_contact_rate"], i))
    chosen = scored[order[0]]
    _, model, stats = found[order[0]]
    out = run / "selected"
    if out.exists():
        shutil.rmtree(out)
    _stage(run, model, stats, out)
    record = {"env": env_id, "seed": seed, "episodes": episodes, "env_kwargs": dict(env_kwargs or {}),
              "rule": "max success_rate - flower_contact_rate", "selected": chosen["name"],
              "candidates": scored}
    write_json(out / "selection.json", record)
    return record
