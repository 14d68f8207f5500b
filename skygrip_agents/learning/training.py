"""Train stable-baselines3 baselines on the SkyGrip envs (train.py's logic; needs the ``train`` extra,
which this module imports: :mod:`skygrip_agents.learning` loads it on first use).

Hyperparameters come from the packaged recipe ``recipes/<algo>.yml`` keyed by env id
(:mod:`~skygrip_agents.learning.recipes`: ``default`` first, then the id's overrides, then the
caller's). Each run writes
``<out>/<algo>/<env>_<n>/``: ``model.zip`` (final) with ``vecnormalize_final.pkl``,
``best_model.zip`` with ``vecnormalize.pkl`` (saved together at each new best, when
observations are normalized), ``evaluations.npz``, ``config.yml`` (the merged
hyperparameters) and ``args.yml``. ``obs_frame: heading`` in the hyperparameters
wraps every env in :class:`skygrip_env.HeadingFrame` and ``fine_features: true``
(``obs_mode="state"`` only) appends :class:`skygrip_env.FineFeatures` after it (the
saved policy applies the same transforms when evaluate.py loads it); ``frame_stack: N`` feeds the
model the last N normalized observations (SB3's ``VecFrameStack``; the saved policy stacks them
the same way). ``curriculum:
{start, step, success, episodes}`` starts the training envs at ``start_spread=start``
and widens it as their episodes succeed
(:class:`skygrip_agents.learning.callbacks.StartSpreadCurriculum`, ``RUN/curriculum.yml``);
evaluation always scores the full task. The evaluation
episodes during training start from seed ``seed + 10_000``, below the report seeds.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
import yaml
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv, VecFrameStack, VecNormalize

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_agents.common.seeds import check_development_seeds
from skygrip_agents.evaluation import default_workers
from skygrip_agents.learning.callbacks import (
    ProgressCallback,
    SaveNormalizeWithBest,
    StartSpreadCurriculum,
    SyncNormalizeEval,
    TorchThreads,
    WallClock,
    check_curriculum,
)
from skygrip_agents.learning.recipes import (
    RUN_KEYS,
    check_frame_stack,
    load_hyperparams,
    parse_policy_kwargs,
    parse_schedule,
)
from skygrip_agents.learning.runs import latest_checkpoint, next_run_dir, write_records
from skygrip_agents.learning.sb3 import ALGOS, algo_class
from skygrip_agents.learning.selection import select_checkpoint
from skygrip_agents.learning.vector import make_training_env
from skygrip_env import ConfigError, check_obs_frame, wrap_observations

__all__ = ["EVAL_SEED_OFFSET", "VEC_ENVS", "build_model", "train"]

EVAL_SEED_OFFSET = 10_000  # evaluation during training: seeds from seed + EVAL_SEED_OFFSET


def build_model(algo: str, env, params: dict[str, Any], seed: int, her: bool, verbose: int = 1,
                tensorboard_log: str | None = None):
    """The stable-baselines3 model for ``params`` (run keys such as ``n_envs`` left out)."""
    kwargs = {k: parse_schedule(k, v) for k, v in params.items() if k not in RUN_KEYS}
    if isinstance(kwargs.get("policy_kwargs"), str):
        kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs["policy_kwargs"])
    policy = params.get("policy", "MlpPolicy")
    if her:
        policy = "MultiInputPolicy"
        kwargs.update(replay_buffer_class=HerReplayBuffer,
                      replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"))
    elif isinstance(env.observation_space, gym.spaces.Dict):
        policy = "MultiInputPolicy"
    return algo_class(algo)(policy, env, seed=seed, verbose=verbose, device="cpu",
                            tensorboard_log=tensorboard_log, **kwargs)


#: How the training envs run: batched in this process (SkyGripVectorEnv), or SB3's own.
VEC_ENVS = ("batched", "subproc", "dummy")


def train(algo: str = "ppo", env_id: str = "SkyGrip-Align-v0", *, env_kwargs: dict[str, Any] | None = None,
          timesteps: int | None = None, n_envs: int | None = None, seed: int = 0, her: bool = False,
          hyperparams: Path | None = None, eval_freq: int | None = None, eval_episodes: int = 10,
          out: Path = Path("runs"), record: dict[str, Any] | None = None, resume: Path | None = None,
          progress: bool = True, checkpoint_freq: int | None = None, verbose: int = 0,
          vec_env: str = "batched") -> Path:
    """Train ``algo`` on ``env_id``; return the run folder.

    ``timesteps`` / ``n_envs`` override the hyperparameters; the recipe's
    ``env_kwargs`` (YAML) are updated with ``env_kwargs``; ``her`` is HER replay
    (sac / td3 / tqc with ``obs_mode="goal"``); ``eval_freq`` and ``checkpoint_freq``
    are in env steps (default: the recipe's ``eval_freq`` / ``checkpoint_freq``, else 20,000
    and a quarter of the run). ``vec_env`` (:data:`VEC_ENVS`): ``"batched"`` steps the envs in this
    process, batched (:class:`skygrip_env.SkyGripVectorEnv` through
    :class:`~skygrip_agents.learning.vector.SB3VectorEnv`, the physics on both cores; the
    evaluation envs too), ``"subproc"`` in SB3's ``SubprocVecEnv`` (forkserver; one env:
    ``DummyVecEnv``), ``"dummy"`` in SB3's ``DummyVecEnv``; the recipe's ``torch_threads``
    (default 1) sets torch's threads while learning.
    ``resume`` is a run folder: training continues from its newest checkpoint to
    the run's total timesteps, in the same folder. ``record`` is written to
    ``args.yml`` (train.py passes its command line), else this call's arguments.
    Writes TensorBoard logs (``tb/``), ``checkpoints/``, ``walltime.csv`` (env steps against
    wall seconds since the call began, at every evaluation) and ``timing.yml`` (wall seconds
    of learning, env steps, env steps/s, and ``total_wall_seconds`` of the whole call,
    checkpoint selection included) and, with a curriculum, ``curriculum.yml``. A recipe
    with ``select_checkpoint: {episodes: N, seed: S}`` then picks the model on development
    seeds (:func:`skygrip_agents.learning.selection.select_checkpoint`, into ``RUN/selected/``).
    Bad settings raise :class:`skygrip_env.ConfigError`.
    """
    began = time.perf_counter()
    if algo not in ALGOS:
        raise ConfigError(f"algo={algo!r} is not allowed; choose one of {list(ALGOS)}")
    if vec_env not in VEC_ENVS:
        raise ConfigError(f"vec_env={vec_env!r} is not allowed; choose one of {list(VEC_ENVS)}")
    check_development_seeds(seed, EVAL_SEED_OFFSET + 1, f"seed={seed} (its evaluations from seed + "
                            f"{EVAL_SEED_OFFSET})")
    if record is None:
        record = dict(algo=algo, env=env_id, env_kwargs=dict(env_kwargs or {}), timesteps=timesteps,
                      n_envs=n_envs, seed=seed, her=her, hyperparams=hyperparams, eval_freq=eval_freq,
                      eval_episodes=eval_episodes, out=out)
    if resume is not None:
        run = Path(resume)
        if not (run / "config.yml").is_file():
            raise ConfigError(f"resume={str(run)!r} is not a run folder (no config.yml)")
        params = yaml.safe_load((run / "config.yml").read_text())
        if timesteps is not None:  # extend (or shorten) the run
            params["total_timesteps"] = timesteps
            (run / "config.yml").write_text(yaml.safe_dump(params))
    else:
        params = load_hyperparams(algo, env_id, hyperparams)
        if timesteps is not None:
            params["total_timesteps"] = timesteps
        if n_envs is not None:
            params["n_envs"] = n_envs
        params["env_kwargs"] = {**(params.get("env_kwargs") or {}), **(env_kwargs or {})}
    env_kwargs = dict(params.get("env_kwargs") or {})
    if eval_freq is None:
        eval_freq = params.get("eval_freq", 20_000)
    if isinstance(eval_freq, bool) or not isinstance(eval_freq, int) or eval_freq < 1:
        raise ConfigError(f"eval_freq={eval_freq!r} must be an integer >= 1 (env steps)")
    selection = _selection_of(params)  # checked before any env starts
    for key, value in params.items():
        parse_schedule(key, value)  # a bad lin_X schedule too
    curriculum = check_curriculum(params.get("curriculum"))
    if curriculum and "start_spread" in env_kwargs:
        raise ConfigError("a recipe with a curriculum sets start_spread itself; drop start_spread="
                          f"{env_kwargs['start_spread']!r} from env_kwargs")
    her = her or bool(params.get("her", False))
    if her and (algo in ("ppo", "ppo_lstm") or env_kwargs.get("obs_mode") != "goal"):
        raise ConfigError("--her needs --algo sac|td3|tqc and --env-kwargs obs_mode=goal")

    obs_frame = check_obs_frame(str(params.get("obs_frame", "world")))
    fine = params.get("fine_features", False)
    if not isinstance(fine, bool):
        raise ConfigError(f"fine_features={fine!r} in the hyperparameters must be true or false")
    if fine and env_kwargs.get("obs_mode", "state") != "state":
        raise ConfigError(f"fine_features: true needs obs_mode='state'; the recipe has "
                          f"obs_mode={env_kwargs.get('obs_mode')!r}")
    frame_stack = check_frame_stack(params.get("frame_stack", 1))
    if frame_stack > 1 and (her or env_kwargs.get("obs_mode", "state") != "state"):
        raise ConfigError(f"frame_stack: {frame_stack} needs obs_mode='state' (not HER, not rgbd)")
    n_envs = int(params.get("n_envs", 1))
    torch_threads = params.get("torch_threads", 1)
    if isinstance(torch_threads, bool) or not isinstance(torch_threads, int) or torch_threads < 1:
        raise ConfigError(f"torch_threads={torch_threads!r} in the hyperparameters must be an integer >= 1")
    gym.make(env_id, **env_kwargs).close()  # bad kwargs fail here, in one line, not inside a worker
    env, eval_env = _training_envs(vec_env, env_id, n_envs, seed, env_kwargs, obs_frame, fine, eval_episodes)
    if resume is None:
        run = next_run_dir(Path(out), algo, env_id)
        write_records(run, params, record)
    normalize = bool(params.get("normalize", False)) and not her
    checkpoint, stats = latest_checkpoint(run) if resume is not None else (None, None)
    if resume is not None and checkpoint is None:
        raise ConfigError(f"resume={str(run)!r}: no checkpoint in {run / 'checkpoints'}")
    if normalize:
        env = VecNormalize.load(str(stats), env) if stats else \
            VecNormalize(env, norm_obs=True, norm_reward=True, gamma=params.get("gamma", 0.99))
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    normalized, normalized_eval = (env, eval_env) if normalize else (None, None)
    if frame_stack > 1:  # the last frame_stack normalized observations, as SB3Agent stacks them
        env, eval_env = VecFrameStack(env, frame_stack), VecFrameStack(eval_env, frame_stack)
    tensorboard = str(run / "tb") if _has_tensorboard() else None
    if checkpoint is not None:
        model = algo_class(algo).load(checkpoint, env=env, device="cpu", tensorboard_log=tensorboard)
    else:
        model = build_model(algo, env, params, seed, her, verbose=verbose, tensorboard_log=tensorboard)
    total = int(params["total_timesteps"])
    every = int(checkpoint_freq or params.get("checkpoint_freq", max(total // 4, 1)))
    callbacks = [
        SyncNormalizeEval(eval_env, normalized, normalized_eval_env=normalized_eval,
                          best_model_save_path=str(run),
                          log_path=str(run), eval_freq=max(eval_freq // n_envs, 1),
                          n_eval_episodes=eval_episodes, deterministic=True,
                          callback_on_new_best=SaveNormalizeWithBest(normalized, run / "vecnormalize.pkl")),
        CheckpointCallback(save_freq=max(every // n_envs, 1), save_path=str(run / "checkpoints"),
                           save_vecnormalize=normalize),
    ]
    callbacks.append(WallClock(run / "walltime.csv", max(eval_freq // n_envs, 1), began))
    if vec_env == "batched" and torch_threads > 1:
        callbacks.append(TorchThreads(rollout=1, update=torch_threads))  # the physics has the cores meanwhile
    if checkpoint is not None:
        callbacks[0].continue_from(run / "evaluations.npz")
    if curriculum:
        callbacks.append(StartSpreadCurriculum(**curriculum, path=run / "curriculum.yml"))
    if progress:
        callbacks.append(ProgressCallback(total, f"{algo} {env_id} seed {seed}"))
    threads = torch.get_num_threads()
    # The recipe's torch_threads (default 1) while learning: with the envs in subprocesses a second
    # thread spin-waits beside them (40,960 PPO steps on Approach: 943 env steps/s with two
    # threads, 1,293 with one); with the batched envs TorchThreads gives torch one thread while
    # the physics runs, the recipe's during the update (benchmarks/train_speed.py).
    torch.set_num_threads(1 if vec_env == "batched" else torch_threads)
    start, done = time.perf_counter(), model.num_timesteps
    try:
        model.learn(total_timesteps=max(total - done, 0), callback=CallbackList(callbacks),
                    reset_num_timesteps=checkpoint is None, tb_log_name=algo)
    finally:
        torch.set_num_threads(threads)
    wall = time.perf_counter() - start
    model.save(run / "model")
    if normalize:  # the final model's statistics, beside model.zip
        normalized.save(str(run / "vecnormalize_final.pkl"))
    steps = model.num_timesteps - done
    timing = {"wall_seconds": round(wall, 1), "env_steps": int(steps),
              "env_steps_per_second": round(steps / max(wall, 1e-9), 1), "n_envs": n_envs,
              "resumed_from_steps": int(done), "vec_env": vec_env}
    (run / "timing.yml").write_text(yaml.safe_dump(timing))
    env.close()
    eval_env.close()
    if selection:
        select_checkpoint(run, selection["episodes"], selection["seed"], workers=default_workers(),
                          env_id=env_id, env_kwargs=selection["env_kwargs"])
    timing["total_wall_seconds"] = round(time.perf_counter() - began, 1)  # train.py's whole call, selection in
    (run / "timing.yml").write_text(yaml.safe_dump(timing))
    return run


def _training_envs(vec_env: str, env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], obs_frame: str,
                   fine: bool, eval_episodes: int):
    """The training and evaluation ``VecEnv`` s of ``vec_env`` with the recipe's observation
    transforms; training envs seeded from ``seed``, evaluation ones from ``seed + EVAL_SEED_OFFSET``."""
    if vec_env == "batched":
        env = make_training_env(env_id, n_envs, seed, env_kwargs, obs_frame=obs_frame, fine_features=fine)
        # Evaluation episodes split over a few batched envs (evaluate_policy counts them per env).
        eval_env = make_training_env(env_id, min(eval_episodes, 8), seed + EVAL_SEED_OFFSET, env_kwargs,
                                     obs_frame=obs_frame, fine_features=fine)
        return env, eval_env
    wrapper = {"wrapper_class": wrap_observations, "wrapper_kwargs": {"obs_frame": obs_frame, "fine_features": fine}}
    vec_kwargs = dict(vec_env_cls=SubprocVecEnv, vec_env_kwargs=dict(start_method="forkserver")) \
        if n_envs > 1 and vec_env == "subproc" else {}
    # "skygrip_env:" makes each subprocess import skygrip_env (which registers the ids) before gym.make.
    env = make_vec_env(f"skygrip_env:{env_id}", n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
                       **vec_kwargs, **wrapper)
    eval_env = make_vec_env(env_id, n_envs=1, seed=seed + EVAL_SEED_OFFSET, env_kwargs=env_kwargs, **wrapper)
    return env, eval_env


def _selection_of(params: dict[str, Any]) -> dict[str, int] | None:
    """The recipe's ``select_checkpoint`` (``{episodes, seed, env_kwargs}``, defaults 100, 7000 and the
    env's defaults: the conditions the candidates are scored in), or None."""
    value = params.get("select_checkpoint")
    if value is None or value is False:
        return None
    if value is True:
        value = {}
    if not isinstance(value, dict) or set(value) - {"episodes", "seed", "env_kwargs"}:
        raise ConfigError(f"select_checkpoint={value!r} must be true or a mapping of episodes, seed and "
                          "env_kwargs")
    episodes, seed = value.get("episodes", 100), value.get("seed", 7000)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        raise ConfigError(f"select_checkpoint.episodes={episodes!r} must be an integer >= 1")
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise ConfigError(f"select_checkpoint.seed={seed!r} must be an integer")
    check_development_seeds(seed, episodes)
    env_kwargs = value.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"select_checkpoint.env_kwargs={env_kwargs!r} must be a mapping of env arguments")
    return {"episodes": episodes, "seed": seed, "env_kwargs": env_kwargs}


def _has_tensorboard() -> bool:
    try:
        import tensorboard  # noqa: F401  (optional: TensorBoard logs only when it is installed)
    except ImportError:
        return False
    return True
