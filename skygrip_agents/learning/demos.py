"""The expert's demonstrations as Minari datasets (needs the ``data`` extra: ``minari[hdf5]``).

:func:`collect_demos` plays an agent (the classical expert by default) on episodes
``seed, seed + 1, ...`` through Minari's ``DataCollector`` and writes a dataset
under ``MINARI_DATASETS_PATH`` (Minari's default folder otherwise) with:

* observations as the env gives them (``state``, ``goal`` or ``rgbd``; images uint8),
  actions, rewards, terminations, truncations and each episode's reset seed;
* per-step infos for the metric: ``is_success``, ``ee_error`` (m), ``flower_contact``;
* the env spec (with its kwargs), an evaluation env spec (the same id at its default
  settings), reference scores (``ref_min_score``: a uniform random policy's mean
  return over ``ref_episodes`` episodes; ``ref_max_score``: the recorded agent's
  mean return) and a description.

So ``minari.load_dataset(id)`` and ``dataset.recover_environment()`` work.
:func:`load_demos` loads one with errors that say what to do.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_agents.common.seeds import check_development_seeds
from skygrip_agents.evaluation import AgentFactory
from skygrip_agents.mission import ClassicalExpert
from skygrip_env import ConfigError

__all__ = ["INFO_KEYS", "collect_demos", "load_demos", "require_minari"]

#: The per-step info entries recorded in the datasets.
INFO_KEYS = ("is_success", "ee_error", "flower_contact")


def require_minari():
    """The ``minari`` module, or a ConfigError naming the extra to install."""
    try:
        import minari  # heavy and optional (the data extra): loaded on first use
    except ImportError as exc:
        raise ConfigError("the demonstration datasets need Minari: pip install 'skygrip[data]' "
                          "(minari[hdf5])") from exc
    return minari


def _step_callback():
    StepDataCallback = require_minari().StepDataCallback  # noqa: N806  (a class)

    class MetricInfos(StepDataCallback):
        """Keeps the metric's info entries only (the rest vary in type between steps)."""

        def __call__(self, env, obs, info, action=None, rew=None, terminated=None, truncated=None):
            data = super().__call__(env, obs=obs, info=info, action=action, rew=rew, terminated=terminated,
                                    truncated=truncated)
            data["info"] = {"is_success": np.bool_(info.get("is_success", False)),
                            "ee_error": np.float64(info.get("ee_error", np.nan)),
                            "flower_contact": np.bool_(info.get("flower_contact", False))}
            return data

    return MetricInfos


def _episode_return(env: gym.Env, policy, seed: int) -> float:
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += float(reward)
        done = terminated or truncated
    return total


def collect_demos(env_id: str, episodes: int, dataset_id: str, *, seed: int = 0,
                  env_kwargs: dict[str, Any] | None = None, agent: AgentFactory | None = None,
                  ref_episodes: int = 10, progress: bool = False):
    """Record ``episodes`` episodes of ``agent`` (a factory; default the classical expert) on
    ``env_id`` into the Minari dataset ``dataset_id``; seeds ``seed`` .. ``seed + episodes - 1``
    must be development seeds.

    Returns the ``MinariDataset``. An existing ``dataset_id`` raises ConfigError
    (delete it with ``minari delete ID``); nothing is written if collection fails.
    """
    minari = require_minari()
    agent = agent if agent is not None else ClassicalExpert()
    if episodes < 1:
        raise ConfigError(f"episodes={episodes} must be at least 1")
    check_development_seeds(seed, episodes, "demonstrations")
    if dataset_id in minari.list_local_datasets():
        raise ConfigError(f"dataset {dataset_id!r} exists already; choose another id or delete it "
                          f"(minari delete {dataset_id})")
    env_kwargs = dict(env_kwargs or {})
    env = gym.make(env_id, **env_kwargs)
    collector = minari.DataCollector(env, step_data_callback=_step_callback(), record_infos=True)
    player = agent(env)
    returns, successes = [], 0
    iterator = range(episodes)
    if progress:
        from tqdm import tqdm  # the eval extra, for the progress bar only

        iterator = tqdm(iterator, desc=f"{agent.name} on {env_id}", unit="episode")
    for i in iterator:
        obs, _ = collector.reset(seed=seed + i)
        player.reset(seed + i)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = collector.step(player.act(obs))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
        successes += bool(info["is_success"])
    random_env = gym.make(env_id, **env_kwargs)
    random_env.action_space.seed(seed)
    ref_min = float(np.mean([_episode_return(random_env, lambda _: random_env.action_space.sample(), seed + i)
                             for i in range(ref_episodes)]))
    random_env.close()
    description = (f"{agent.name} on {env_id} ({env_kwargs or 'default settings'}), {episodes} episodes from seed "
                   f"{seed} (episode i reset with seed {seed} + i); success {successes}/{episodes} on the "
                   "5 cm contactless metric. Infos: is_success, ee_error (m), flower_contact. "
                   "ref_min_score: uniform random actions; ref_max_score: the recorded agent.")
    with warnings.catch_warnings():  # Minari asks for an e-mail address; the project has none to give
        warnings.filterwarnings("ignore", message=".*author_email.*")
        dataset = collector.create_dataset(
            dataset_id=dataset_id, eval_env=gym.spec(env_id), algorithm_name=f"SkyGrip {agent.name}",
            author="SkyGrip", code_permalink="scripts/collect_demos.py", ref_min_score=ref_min,
            ref_max_score=float(np.mean(returns)), description=description,
            requirements=[f"skygrip=={skygrip_env.__version__}"])
    collector.close()
    return dataset


def load_demos(dataset_id: str):
    """``minari.load_dataset(dataset_id)`` with a ConfigError that says what is wrong."""
    minari = require_minari()
    local = minari.list_local_datasets()
    if dataset_id not in local:
        known = ", ".join(sorted(local)) or "none"
        raise ConfigError(f"no Minari dataset {dataset_id!r} (local datasets: {known}); record one with "
                          f"python scripts/collect_demos.py --env ENV --episodes N --dataset-id {dataset_id}")
    try:
        dataset = minari.load_dataset(dataset_id)
        # Minari reads lazily: open the data now, so a damaged file fails here and not mid-training.
        next(iter(dataset.storage.get_episodes([0])))
        return dataset
    except Exception as exc:  # a truncated or foreign file: h5py, JSON or metadata errors
        raise ConfigError(f"cannot read the Minari dataset {dataset_id!r}: {type(exc).__name__}: {exc} "
                          f"(delete it with `minari delete {dataset_id}` and record it again)") from exc
