"""Behaviour cloning (BC) and DAgger of the classical expert, state observations.

* :func:`train_bc` fits an MLP policy (:func:`~skygrip_agents.learning.imitation.fit`) to a
  Minari dataset of the expert (``scripts/collect_demos.py``).
* :func:`train_dagger` (Ross et al., 2011): the learner flies, the expert labels every
  state it visits (the expert runs alongside on the same observations, so its FSM,
  observer and plan follow the learner's trajectory), the labels are aggregated and the
  policy refitted. Round 0 flies the expert itself (or, given a Minari dataset of it,
  starts from that dataset); round ``r`` executes the expert's action with probability
  ``beta ** r`` (:class:`DaggerSettings`).

Both write a run folder ``<out>/<algo>/<env>_<n>/`` with ``policy.pt`` (weights,
observation statistics and the settings record), ``config.yml``, ``args.yml`` and
``timing.yml``; ``evaluate.py --agent torch:PATH/policy.pt`` scores it.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_agents.common.seeds import check_development_seeds
from skygrip_agents.common.settings import Settings, integer, real, setting
from skygrip_agents.expert import ExpertAgent, settings_for_env
from skygrip_agents.learning.demos import load_demos
from skygrip_agents.learning.imitation import FitSettings, TorchPolicyAgent, fit, policy_record
from skygrip_agents.learning.policy_files import save_policy
from skygrip_agents.learning.policy_inputs import stack_history
from skygrip_agents.learning.runs import next_run_dir, write_records
from skygrip_env import ConfigError, check_obs_frame

__all__ = ["DaggerSettings", "train_bc", "train_dagger"]


@dataclass(frozen=True)
class DaggerSettings(Settings):
    """DAgger's rounds (:func:`train_dagger`); each round's fit is :class:`~skygrip_agents.learning.FitSettings`."""

    rounds: int = setting(6, integer(1, 99), "DAgger rounds (round r flies seeds seed + 1000 r + i)")
    episodes_per_round: int = setting(40, integer(1, 1000), "episodes flown per round")
    beta: float = setting(0.5, real(0.0, 1.0), "the expert flies round r's steps with probability beta ** r")


def _split_options(options: dict[str, Any]) -> tuple[DaggerSettings, FitSettings]:
    """``train_dagger``'s keyword options as (DAgger's, the fit's) settings; unknown names refused."""
    rounds = {k: v for k, v in options.items() if k in DaggerSettings.field_names()}
    return DaggerSettings.from_mapping(rounds), FitSettings.from_mapping(
        {k: v for k, v in options.items() if k not in rounds})


def _write_run(run: Path, policy, settings: dict, record: dict, wall: float, samples: int) -> Path:
    save_policy(run / "policy.pt", policy, settings)
    write_records(run, settings, record, {"wall_seconds": round(wall, 1), "samples": int(samples)})
    return run


def _check_state_env(env_id: str, env_kwargs: dict) -> None:
    if env_kwargs.get("obs_mode", "state") != "state":
        raise ConfigError(f"BC and DAgger train on obs_mode='state', got obs_mode={env_kwargs['obs_mode']!r}")
    gym.spec(env_id)  # an unknown id fails here


def _with_history(episode: list | np.ndarray, history: int) -> list | np.ndarray:
    """One episode's observations as the policy reads them: as they are, or with ``history``
    past ones stacked beside each (:func:`~skygrip_agents.learning.policy_inputs.stack_history`)."""
    return list(stack_history(np.asarray(episode), history)) if history else episode


def _dataset_pairs(env_id: str, dataset_id: str, history: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(states, actions) of the Minari dataset ``dataset_id``, which must be ``env_id``'s, state obs;
    with ``history``, each state stacked with the ones before it in its episode."""
    dataset = load_demos(dataset_id)
    spec = dataset.spec.env_spec
    if spec is not None and spec.id != env_id:
        raise ConfigError(f"dataset {dataset_id!r} was recorded on {spec.id}, not {env_id}")
    _check_state_env(env_id, dict(spec.kwargs) if spec is not None else {})
    states, actions = [], []
    for episode in dataset.iterate_episodes():
        observed = np.asarray(episode.observations)[:-1]  # the observation each action answered
        states.append(np.asarray(_with_history(observed, history)))
        actions.append(np.asarray(episode.actions))
    return np.concatenate(states), np.concatenate(actions)


def train_bc(env_id: str, dataset_id: str, *, seed: int = 0, obs_frame: str = "heading",
             out: Path = Path("runs"), record: dict | None = None, fine_features: bool = False,
             history: int = 0, **fit_options) -> Path:
    """Behaviour cloning from the Minari dataset ``dataset_id``; returns the run folder.

    ``fit_options`` are :class:`~skygrip_agents.learning.FitSettings` fields (e.g. ``epochs=60``);
    ``history``: the policy also reads that many past observations
    (:class:`~skygrip_agents.learning.policy_inputs.PolicyInputs`).
    """
    check_obs_frame(obs_frame)
    fit_settings = FitSettings.from_mapping(fit_options)
    settings = policy_record("bc", env_id, obs_frame, fit_settings, {}, fine_features, history)
    states, actions = _dataset_pairs(env_id, dataset_id, history)
    start = time.perf_counter()
    policy, loss = fit(states, actions, obs_frame=obs_frame, seed=seed, settings=fit_settings,
                       fine_features=fine_features)
    wall = time.perf_counter() - start
    run = next_run_dir(Path(out), "bc", env_id)
    settings.update({"dataset": dataset_id, "final_loss": loss, "seed": seed})
    record = record or dict(algo="bc", env=env_id, dataset=dataset_id, seed=seed, obs_frame=obs_frame)
    return _write_run(run, policy, settings, record, wall, len(states))


def _rollouts(env_id: str, env_kwargs: dict, expert_settings, learner, beta: float, episodes: int,
              seed: int, rng: np.random.Generator, history: int = 0):
    """Fly ``episodes`` episodes, the learner (or with probability ``beta`` the expert) acting; return
    (states, expert labels, successes), each state stacked with its ``history``."""
    env = gym.make(env_id, **env_kwargs)
    u = env.unwrapped
    expert = ExpertAgent(expert_settings, "state", "rates", u.control_dt)
    states, labels, successes = [], [], 0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        expert.reset(seed + i)
        if learner is not None:
            learner.reset(seed + i)
        done, episode = False, []
        while not done:
            label = expert.act(obs)
            episode.append(obs)
            labels.append(label)
            expert_flies = learner is None or rng.random() < beta
            # a learner with a history sees every step (its past must hold what was flown), acting or not
            if learner is not None and not (expert_flies and learner.stateless):
                proposal = learner.act(obs)
            action = label if expert_flies else proposal
            expert.applied(action)  # its observer must see what was flown, not its own proposal
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        states += _with_history(episode, history)
        successes += bool(info["is_success"])
    env.close()
    return states, labels, successes


def train_dagger(env_id: str, *, seed: int = 0, obs_frame: str = "heading", env_kwargs: dict | None = None,
                 out: Path = Path("runs"), record: dict | None = None, progress: bool = False,
                 fine_features: bool = False, dataset_id: str | None = None, history: int = 0,
                 **options) -> Path:
    """DAgger with the classical expert as the teacher; returns the run folder.

    ``options`` are :class:`DaggerSettings` fields (``rounds``, ``episodes_per_round``, ``beta``)
    and :class:`~skygrip_agents.learning.FitSettings` fields (each round's fit). Episodes of
    round ``r`` use seeds ``seed + 1000 r + i`` (development seeds). ``dataset_id`` (a Minari
    dataset of the expert on ``env_id``) replaces round 0's expert flights: the aggregate
    starts from its (state, action) pairs, so round 0 is BC on it. ``history``: the policy also
    reads that many past observations (the learner keeps them as it flies). ``round_log`` in
    ``config.yml`` lists each round's samples and the success of the episodes flown in it.
    """
    check_obs_frame(obs_frame)
    env_kwargs = dict(env_kwargs or {})
    _check_state_env(env_id, env_kwargs)
    dagger, fit_settings = _split_options(options)
    rounds, episodes_per_round, beta = dagger.rounds, dagger.episodes_per_round, dagger.beta
    check_development_seeds(seed, 1000 * (rounds - 1) + episodes_per_round, "DAgger's episodes")
    expert_settings = settings_for_env(env_id)
    rng = np.random.default_rng(seed)
    settings = policy_record("dagger", env_id, obs_frame, fit_settings, {}, fine_features, history)
    states, labels, log = [], [], []
    if dataset_id is not None:
        if env_kwargs:
            raise ConfigError("DAgger from a dataset flies the dataset's own env settings; drop env_kwargs")
        data_states, data_actions = _dataset_pairs(env_id, dataset_id, history)
        states, labels = list(data_states), list(data_actions)
    policy, learner, loss = None, None, float("nan")
    start = time.perf_counter()
    for r in range(rounds):
        flown = 0 if r == 0 and dataset_id is not None else episodes_per_round
        successes = 0
        if flown:
            new_states, new_labels, successes = _rollouts(env_id, env_kwargs, expert_settings, learner,
                                                          beta ** r if learner is not None else 1.0,
                                                          flown, seed + 1000 * r, rng, history)
            states += new_states
            labels += new_labels
        policy, loss = fit(np.array(states), np.array(labels), obs_frame=obs_frame, seed=seed + r,
                           settings=fit_settings, fine_features=fine_features)
        learner = TorchPolicyAgent(policy=policy, record={"obs_frame": obs_frame, "fine_features": fine_features,
                                                          "history": history})
        log.append({"round": r, "samples": len(states), "episodes": flown,
                    "success_flown": successes / flown if flown else None,
                    "expert_share": 1.0 if r == 0 else beta ** r, "loss": loss})
        if progress:
            source = (f"success of the episodes flown {successes}/{flown}" if flown
                      else f"dataset {dataset_id}")
            print(f"dagger {env_id} round {r}: {len(states)} samples, {source}, loss {loss:.4f}", flush=True)
    wall = time.perf_counter() - start
    run = next_run_dir(Path(out), "dagger", env_id)
    settings.update({**asdict(dagger), "seed": seed, "dataset": dataset_id, "env_kwargs": env_kwargs,
                     "final_loss": loss, "round_log": log})
    record = record or dict(algo="dagger", env=env_id, seed=seed, rounds=rounds,
                            episodes_per_round=episodes_per_round, beta=beta, obs_frame=obs_frame,
                            history=history)
    return _write_run(run, policy, settings, record, wall, len(states))
