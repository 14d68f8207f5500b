"""The training recipes: hyperparameters in YAML keyed by env id (rl-baselines3-zoo style), packaged.

``recipes/<algo>.yml`` (inside the package, read with :mod:`importlib.resources`, so an
installed SkyGrip finds them) maps ``default`` and env ids to stable-baselines3 arguments
and the run's own keys (:data:`RUN_KEYS`: ``n_envs``, ``total_timesteps``, ``normalize``,
``env_kwargs``, ``obs_frame``, ``fine_features``, ``select_checkpoint``, ``curriculum``, ...);
:func:`load_hyperparams` merges ``default``, then the id's section; ``learning_rate`` and
``clip_range`` may be ``lin_X`` (:func:`parse_schedule`: from X at the start to 0 at the end).
"""

from __future__ import annotations

import ast
from importlib import resources
from pathlib import Path
from typing import Any

from skygrip_env import ConfigError

__all__ = ["MAX_FRAME_STACK", "RECIPES", "RUN_KEYS", "SCHEDULE_KEYS", "check_frame_stack", "load_hyperparams",
           "parse_policy_kwargs", "parse_schedule", "recipe_path"]

#: The packaged recipes folder (a Traversable: a folder on disk, or inside a zip).
RECIPES = resources.files("skygrip_agents.learning") / "recipes"
#: The keys of a recipe that configure the run, not the stable-baselines3 model.
RUN_KEYS = ("policy", "n_envs", "total_timesteps", "normalize", "her", "env_kwargs", "checkpoint_freq",
            "obs_frame", "fine_features", "select_checkpoint", "curriculum", "torch_threads",
            "eval_freq", "frame_stack")

#: The most observations a recipe's ``frame_stack`` may stack.
MAX_FRAME_STACK = 16


def check_frame_stack(value: Any) -> int:
    """A recipe's ``frame_stack``: the model reads the last N (normalized) observations, the current
    one last, zeros before the episode's start (stable-baselines3's ``VecFrameStack``); 1 = off."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_FRAME_STACK:
        raise ConfigError(f"frame_stack={value!r} in the hyperparameters must be an integer in "
                          f"[1, {MAX_FRAME_STACK}] (1: the current observation only)")
    return value


#: The stable-baselines3 arguments that take a schedule: ``lin_X`` in a recipe falls linearly from X to 0.
SCHEDULE_KEYS = ("learning_rate", "clip_range")


def parse_schedule(key: str, value: Any) -> Any:
    """``value`` of the hyperparameter ``key``; ``"lin_X"`` (rl-baselines3-zoo's spelling) becomes a
    schedule of SB3's remaining progress (1 at the start, 0 at the end): ``progress * X``."""
    if not isinstance(value, str) or key not in SCHEDULE_KEYS:
        return value
    head, sep, number = value.partition("_")
    try:
        start = float(number) if head == "lin" and sep else None
    except ValueError:
        start = None
    if start is None or not start > 0:
        raise ConfigError(f"{key}={value!r} in the hyperparameters: expected a number or lin_X with X > 0 "
                          f"(e.g. lin_3e-4, falling linearly to 0)")
    from stable_baselines3.common.utils import LinearSchedule  # the train extra

    return LinearSchedule(start, 0.0, 1.0)  # picklable, unlike a lambda


def recipe_path(algo: str) -> Any:
    """The packaged recipe of ``algo`` (``recipes/<algo>.yml``)."""
    return RECIPES / f"{algo}.yml"


def load_hyperparams(algo: str, env_id: str, path: Path | str | Any | None = None) -> dict[str, Any]:
    """Merged hyperparameters: ``default`` then the env id's section of the YAML file ``path`` (a path,
    or a packaged resource; default: the packaged recipe of ``algo``)."""
    import yaml  # the train extra

    source = recipe_path(algo) if path is None else Path(path) if isinstance(path, str) else path
    try:
        table = yaml.safe_load(source.read_text()) or {}
    except OSError as exc:
        raise ConfigError(f"hyperparameters {source}: {exc.strerror or exc} (pass hyperparams=PATH, "
                          f"train.py --hyperparams PATH)") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"hyperparameters {source} are not valid YAML: {exc}") from exc
    if not isinstance(table, dict):
        raise ConfigError(f"hyperparameters {source}: expected a mapping of sections, "
                          f"got {type(table).__name__}")
    params = dict(table.get("default", {}))
    params.update(table.get(env_id, {}))
    return params


def parse_policy_kwargs(text: str) -> dict:
    """Parse ``dict(...)`` / ``{...}`` policy kwargs without eval()."""
    tree = ast.parse(text, mode="eval").body
    if isinstance(tree, ast.Call) and getattr(tree.func, "id", None) == "dict":
        return {kw.arg: _literal(kw.value) for kw in tree.keywords}
    return ast.literal_eval(text)


def _literal(node):
    if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "dict":
        return {kw.arg: _literal(kw.value) for kw in node.keywords}
    return ast.literal_eval(node)
