"""Train stable-baselines3 baselines on the SkyGrip envs (train.py's logic; needs the ``train`` extra).

Hyperparameters come from ``hyperparams/<algo>.yml`` keyed by env id (``default``
first, then the id's overrides, then the caller's). Each run writes
``<out>/<algo>/<env>_<n>/``: ``model.zip`` (final) with ``vecnormalize_final.pkl``,
``best_model.zip`` with ``vecnormalize.pkl`` (saved together at each new best, when
observations are normalized), ``evaluations.npz``, ``config.yml`` (the merged
hyperparameters) and ``args.yml``. The evaluation episodes during training start
from seed ``seed + 10_000``, below the report seeds (100,000 up).
"""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_env import ConfigError

__all__ = ["ALGOS", "HYPERPARAMS", "EVAL_SEED_OFFSET", "REPORT_SEEDS", "load_hyperparams", "next_run_dir",
           "build_model", "parse_policy_kwargs", "SyncNormalizeEval", "SaveNormalizeWithBest", "train"]

ALGOS = ("ppo", "sac", "td3")
HYPERPARAMS = Path(__file__).resolve().parents[1] / "hyperparams"  # the repository's hyperparams/
EVAL_SEED_OFFSET = 10_000  # evaluation during training: seeds from seed + EVAL_SEED_OFFSET
REPORT_SEEDS = 100_000  # the reported figures' seeds start here: training never sees them
_RUN_KEYS = ("policy", "n_envs", "total_timesteps", "normalize", "her")


def load_hyperparams(algo: str, env_id: str, path: Path | None = None) -> dict[str, Any]:
    """Merged hyperparameters: ``default`` then the env id's section of the YAML file."""
    path = Path(path) if path else HYPERPARAMS / f"{algo}.yml"
    try:
        table = yaml.safe_load(path.read_text()) or {}
    except OSError as exc:
        raise ConfigError(f"hyperparameters {path}: {exc.strerror or exc} (pass hyperparams=PATH, "
                          f"train.py --hyperparams PATH)") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"hyperparameters {path} are not valid YAML: {exc}") from exc
    if not isinstance(table, dict):
        raise ConfigError(f"hyperparameters {path}: expected a mapping of sections, "
                          f"got {type(table).__name__}")
    params = dict(table.get("default", {}))
    params.update(table.get(env_id, {}))
    return params


def next_run_dir(out: Path, algo: str, env_id: str) -> Path:
    """Create and return ``out/algo/env_id_<n>`` with the next free ``n``."""
    base = out / algo
    base.mkdir(parents=True, exist_ok=True)
    suffixes = (p.name.rsplit("_", 1)[1] for p in base.glob(f"{env_id}_*"))
    taken = [int(s) for s in suffixes if s.isdigit()]
    run = base / f"{env_id}_{max(taken, default=0) + 1}"
    run.mkdir()
    return run


def build_model(algo: str, env, params: dict[str, Any], seed: int, her: bool):
    """The stable-baselines3 model for ``params`` (run keys such as ``n_envs`` left out)."""
    import stable_baselines3 as sb3

    kwargs = {k: v for k, v in params.items() if k not in _RUN_KEYS}
    if isinstance(kwargs.get("policy_kwargs"), str):
        kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs["policy_kwargs"])
    policy = params.get("policy", "MlpPolicy")
    if her:
        from stable_baselines3 import HerReplayBuffer

        policy = "MultiInputPolicy"
        kwargs.update(replay_buffer_class=HerReplayBuffer,
                      replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"))
    elif isinstance(env.observation_space, gym.spaces.Dict):
        policy = "MultiInputPolicy"
    cls = getattr(sb3, algo.upper())
    return cls(policy, env, seed=seed, verbose=1, device="cpu", **kwargs)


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


class SyncNormalizeEval(EvalCallback):
    """EvalCallback whose eval env shares the training env's observation statistics.

    ``train_env`` and ``eval_env`` are VecNormalize wrappers, or ``train_env`` is None
    (no normalization).
    """

    def __init__(self, eval_env, train_env=None, **kwargs) -> None:
        super().__init__(eval_env, **kwargs)
        self._normalized_eval_env = eval_env
        self._train_env = train_env

    def _on_step(self) -> bool:
        if self._train_env is not None:
            self._normalized_eval_env.obs_rms = self._train_env.obs_rms
        return super()._on_step()


class SaveNormalizeWithBest(BaseCallback):
    """On each new best model: save the VecNormalize statistics beside it (same moment), if any."""

    def __init__(self, vec_normalize, path: Path) -> None:
        super().__init__()
        self._vec_normalize = vec_normalize
        self._path = path

    def _on_step(self) -> bool:
        if self._vec_normalize is not None:
            self._vec_normalize.save(str(self._path))
        return True


def train(algo: str = "ppo", env_id: str = "SkyGrip-Align-v0", *, env_kwargs: dict[str, Any] | None = None,
          timesteps: int | None = None, n_envs: int | None = None, seed: int = 0, her: bool = False,
          hyperparams: Path | None = None, eval_freq: int = 20_000, eval_episodes: int = 10,
          out: Path = Path("runs"), record: dict[str, Any] | None = None) -> Path:
    """Train ``algo`` on ``env_id``; return the run folder.

    ``timesteps`` / ``n_envs`` override the hyperparameters; ``her`` is HER replay
    (sac / td3 with ``obs_mode="goal"``); ``eval_freq`` is in env steps. ``record`` is
    written to ``args.yml`` (train.py passes its command line), else this call's
    arguments. Bad settings raise :class:`skygrip_env.ConfigError`.
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    if algo not in ALGOS:
        raise ConfigError(f"algo={algo!r} is not allowed; choose one of {list(ALGOS)}")
    if seed + EVAL_SEED_OFFSET >= REPORT_SEEDS:
        raise ConfigError(f"seed={seed}: the evaluation seeds from {seed + EVAL_SEED_OFFSET} would reach "
                          f"the report seeds ({REPORT_SEEDS} up); use a seed below "
                          f"{REPORT_SEEDS - EVAL_SEED_OFFSET}")
    env_kwargs = dict(env_kwargs or {})
    if record is None:
        record = dict(algo=algo, env=env_id, env_kwargs=env_kwargs, timesteps=timesteps, n_envs=n_envs,
                      seed=seed, her=her, hyperparams=hyperparams, eval_freq=eval_freq,
                      eval_episodes=eval_episodes, out=out)
    params = load_hyperparams(algo, env_id, hyperparams)
    if timesteps is not None:
        params["total_timesteps"] = timesteps
    if n_envs is not None:
        params["n_envs"] = n_envs
    her = her or bool(params.get("her", False))
    if her and (algo == "ppo" or env_kwargs.get("obs_mode") != "goal"):
        raise ConfigError("--her needs --algo sac|td3 and --env-kwargs obs_mode=goal")

    n_envs = int(params.get("n_envs", 1))
    env = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)  # checks env_kwargs
    eval_env = make_vec_env(env_id, n_envs=1, seed=seed + EVAL_SEED_OFFSET, env_kwargs=env_kwargs)
    run = next_run_dir(Path(out), algo, env_id)
    (run / "config.yml").write_text(yaml.safe_dump(params))
    (run / "args.yml").write_text(yaml.safe_dump({k: str(v) if isinstance(v, Path) else v
                                                  for k, v in record.items()}))
    normalize = bool(params.get("normalize", False)) and not her
    if normalize:
        env = VecNormalize(env, norm_obs=True, norm_reward=True, gamma=params.get("gamma", 0.99))
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    model = build_model(algo, env, params, seed, her)
    callback = SyncNormalizeEval(eval_env, env if normalize else None,
                                 best_model_save_path=str(run), log_path=str(run),
                                 eval_freq=max(eval_freq // n_envs, 1), n_eval_episodes=eval_episodes,
                                 deterministic=True,
                                 callback_on_new_best=SaveNormalizeWithBest(env if normalize else None,
                                                                            run / "vecnormalize.pkl"))
    model.learn(total_timesteps=int(params["total_timesteps"]), callback=callback)
    model.save(run / "model")
    if normalize:  # the final model's statistics, beside model.zip
        env.save(str(run / "vecnormalize_final.pkl"))
    return run
