"""Imitation of the expert in plain torch: behaviour cloning (BC) and DAgger, state observations.

(The ``imitation`` library pins gymnasium 0.29 and stable-baselines3 2.2, so it does
not run with this stack.)

* :func:`train_bc` fits an :class:`MLPPolicy` to a Minari dataset of the expert
  (``scripts/collect_demos.py``): mean-squared error on the actions.
* :func:`train_dagger` (Ross et al., 2011): the learner flies, the expert labels
  every state it visits (the expert runs alongside on the same observations, so its
  FSM, observer and plan follow the learner's trajectory), the labels are
  aggregated and the policy refitted. Round 0 flies the expert itself (or, given a
  Minari dataset of it, starts from that dataset); round ``i`` executes the expert's
  action with probability ``beta ** i``.

Both write a run folder ``<out>/<algo>/<env>_<n>/`` with ``policy.pt`` (weights,
observation statistics and the settings), ``config.yml``, ``args.yml`` and
``timing.yml``; ``evaluate.py --agent torch:PATH/policy.pt`` scores it. Policies read
the state vector in the heading frame (:mod:`skygrip_env.frames`) by default.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_agents.hold_margin import MAX_HOLD_MARGIN, aim_short, hold_margin_of  # noqa: F401  (re-exported)
from skygrip_env import ConfigError, check_obs_frame, state_layout, to_heading_frame
from skygrip_env import fine_features as add_fine_features

_STATE = state_layout("state")  # the state observation's fields

__all__ = ["MLPPolicy", "TorchPolicyAgent", "fit", "load_policy", "policy_agent", "save_policy", "train_bc",
           "train_dagger"]

_DEFAULTS = dict(hidden=(256, 256), epochs=60, batch_size=512, learning_rate=1e-3, weight_decay=1e-5)


def _torch():
    try:
        import torch
    except ImportError as exc:
        raise ConfigError("BC, DAgger and the camera-only student need torch "
                          "(pip install 'skygrip[train]')") from exc
    return torch


def MLPPolicy(obs_dim: int, act_dim: int, hidden=(256, 256)):  # noqa: N802  (a module factory)
    """tanh-squashed MLP from the normalized state to the action, with the statistics as buffers."""
    torch = _torch()
    nn = torch.nn

    class _Policy(nn.Module):
        def __init__(self):
            super().__init__()
            layers, width = [], obs_dim
            for h in hidden:
                layers += [nn.Linear(width, h), nn.ReLU()]
                width = h
            layers.append(nn.Linear(width, act_dim))
            self.net = nn.Sequential(*layers)
            self.register_buffer("obs_mean", torch.zeros(obs_dim))
            self.register_buffer("obs_std", torch.ones(obs_dim))

        def forward(self, obs):
            return torch.tanh(self.net((obs - self.obs_mean) / self.obs_std))

    return _Policy()


def _prepare(states: np.ndarray, obs_frame: str, fine_features: bool = False) -> np.ndarray:
    """The policy's input: the state vectors in ``obs_frame``, and with ``fine_features`` the
    squashed copies of :func:`skygrip_env.fine_features` appended (``tanh(target_rel / 0.1 m)``,
    ``tanh(uav_vel / 0.2 m/s)``: on Approach the normalization's scale is metres, and the
    last centimetres that decide the hold would be a few hundredths of a standard deviation).
    """
    states = np.asarray(states, dtype=np.float32)
    if obs_frame == "heading":
        states = np.stack([to_heading_frame(s, "state") for s in states])
    return add_fine_features(states) if fine_features else states


def fit(states: np.ndarray, actions: np.ndarray, *, obs_frame: str = "heading", seed: int = 0,
        hidden=(256, 256), epochs: int = 60, batch_size: int = 512, learning_rate: float = 1e-3,
        weight_decay: float = 1e-5, policy=None, fine_features: bool = False):
    """Fit a policy to (state, action) pairs (world-frame state vectors); returns (policy, final loss).

    ``policy`` continues training an existing one (its statistics are kept).
    """
    torch = _torch()
    torch.manual_seed(seed)
    x = torch.as_tensor(_prepare(states, obs_frame, fine_features))
    y = torch.as_tensor(np.asarray(actions, dtype=np.float32))
    if x.shape[0] != y.shape[0] or x.shape[0] == 0:
        raise ConfigError(f"fit: {x.shape[0]} states and {y.shape[0]} actions; need as many, at least one")
    if policy is None:
        policy = MLPPolicy(x.shape[1], y.shape[1], hidden)
        policy.obs_mean.copy_(x.mean(0))
        policy.obs_std.copy_(x.std(0).clamp_min(1e-3))
    opt = torch.optim.Adam(policy.parameters(), lr=learning_rate, weight_decay=weight_decay)
    generator = torch.Generator().manual_seed(seed)
    loss = torch.tensor(0.0)
    for _ in range(epochs):
        order = torch.randperm(x.shape[0], generator=generator)
        for start in range(0, x.shape[0], batch_size):
            idx = order[start:start + batch_size]
            loss = torch.mean((policy(x[idx]) - y[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    return policy, float(loss.detach())


def save_policy(path: Path, policy, settings: dict[str, Any]) -> None:
    """``policy.pt``: weights (with the observation statistics) and ``settings`` (written atomically)."""
    torch = _torch()
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"state_dict": policy.state_dict(), "settings": dict(settings)}, tmp)
    tmp.replace(path)


def load_policy(path: Path):
    """(policy, settings) from a ``policy.pt``; a missing or damaged file raises ConfigError."""
    torch = _torch()
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no policy file {path}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        settings = dict(blob["settings"])
        if settings.get("policy") == "cnn":  # the camera-only student (skygrip_agents.student)
            from skygrip_agents.student import CNNPolicy

            policy = CNNPolicy(int(settings["obs_dim"]), int(settings["act_dim"]),
                               visibility=bool(settings.get("track", False)),
                               controller=settings.get("controller"))
        else:
            policy = MLPPolicy(int(settings["obs_dim"]), int(settings["act_dim"]), tuple(settings["hidden"]))
        policy.load_state_dict(blob["state_dict"])
    except Exception as exc:  # not a torch file, truncated, or other keys
        raise ConfigError(f"cannot load {path} as a SkyGrip torch policy: "
                          f"{type(exc).__name__}: {exc}") from exc
    policy.eval()
    return policy, settings


def policy_agent(path: Path | str):
    """The evaluate.py agent of a ``policy.pt`` (``torch:PATH``): a :class:`TorchPolicyAgent` (BC,
    DAgger; state observations) or a :class:`~skygrip_agents.student.StudentAgent` (rgbd)."""
    policy, settings = load_policy(Path(path))
    if settings.get("policy") == "cnn":
        from skygrip_agents.student import StudentAgent

        _torch().set_num_threads(1)  # as StudentAgent(path) does: one core per evaluation worker
        return StudentAgent(policy=policy, settings=settings)
    return TorchPolicyAgent(path, loaded=(policy, settings))


def set_hold_margin(src: Path, dst: Path, margin: float) -> None:
    """Write ``src``'s policy to ``dst`` with ``settings["hold_margin"] = margin`` (m); weights unchanged."""
    hold_margin_of({"hold_margin": margin})
    set_settings(src, dst, hold_margin=float(margin))


def set_settings(src: Path, dst: Path, **values) -> None:
    """Write ``src``'s policy to ``dst`` (atomically) with ``values`` in its settings; weights unchanged."""
    torch = _torch()
    blob = torch.load(Path(src), map_location="cpu", weights_only=True)
    blob = {**blob, "settings": {**blob["settings"], **values}}
    tmp = Path(dst).with_name(Path(dst).name + ".tmp")
    torch.save(blob, tmp)
    tmp.replace(dst)


class TorchPolicyAgent:
    """A policy saved by :func:`save_policy` as an evaluate.py agent (``torch:PATH``), state observations."""

    def __init__(self, path: Path | str, loaded=None) -> None:
        self.policy, self.settings = loaded if loaded is not None else load_policy(Path(path))
        self.obs_frame = check_obs_frame(str(self.settings.get("obs_frame", "world")))
        self.fine_features = bool(self.settings.get("fine_features", False))
        self.hold_margin = hold_margin_of(self.settings)
        self._torch = _torch()

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        if isinstance(obs, dict):
            raise ConfigError("this policy reads state observations (obs_mode='state')")
        obs = np.asarray(obs)
        if self.hold_margin:
            obs = aim_short(obs, self.hold_margin)
        state = _prepare(obs[None], self.obs_frame, self.fine_features)
        with self._torch.no_grad():
            return self.policy(self._torch.as_tensor(state))[0].numpy()

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """stable-baselines3-compatible: (action, state)."""
        return self.act(observation), state


def _settings(algo: str, env_id: str, obs_frame: str, hidden, extra: dict,
              fine_features: bool = False) -> dict[str, Any]:
    from skygrip_env import ACTION_DIM

    size = _STATE.size
    if fine_features:
        size = add_fine_features(np.zeros(size, np.float32)).size
    return {"algo": algo, "env": env_id, "obs_mode": "state", "obs_frame": obs_frame, "obs_dim": size,
            "fine_features": bool(fine_features), "act_dim": ACTION_DIM, "hidden": list(hidden), **extra}


def _write_run(run: Path, policy, settings: dict, record: dict, wall: float, samples: int) -> Path:
    import yaml

    save_policy(run / "policy.pt", policy, settings)
    (run / "config.yml").write_text(yaml.safe_dump(settings))
    (run / "args.yml").write_text(yaml.safe_dump({k: str(v) if isinstance(v, Path) else v
                                                  for k, v in record.items()}))
    (run / "timing.yml").write_text(yaml.safe_dump({"wall_seconds": round(wall, 1), "samples": int(samples)}))
    return run


def _check_state_env(env_id: str, env_kwargs: dict) -> None:
    if env_kwargs.get("obs_mode", "state") != "state":
        raise ConfigError(f"BC and DAgger train on obs_mode='state', got obs_mode={env_kwargs['obs_mode']!r}")
    gym.spec(env_id)  # an unknown id fails here


def _dataset_pairs(env_id: str, dataset_id: str) -> tuple[np.ndarray, np.ndarray]:
    """(states, actions) of the Minari dataset ``dataset_id``, which must be ``env_id``'s, state obs."""
    from skygrip_agents.demos import load_demos

    dataset = load_demos(dataset_id)
    spec = dataset.spec.env_spec
    if spec is not None and spec.id != env_id:
        raise ConfigError(f"dataset {dataset_id!r} was recorded on {spec.id}, not {env_id}")
    _check_state_env(env_id, dict(spec.kwargs) if spec is not None else {})
    states, actions = [], []
    for episode in dataset.iterate_episodes():
        states.append(np.asarray(episode.observations)[:-1])  # the observation each action answered
        actions.append(np.asarray(episode.actions))
    return np.concatenate(states), np.concatenate(actions)


def train_bc(env_id: str, dataset_id: str, *, seed: int = 0, obs_frame: str = "heading",
             out: Path = Path("runs"), record: dict | None = None, fine_features: bool = False,
             **fit_kwargs) -> Path:
    """Behaviour cloning from the Minari dataset ``dataset_id``; returns the run folder."""
    from skygrip_agents.training import next_run_dir

    check_obs_frame(obs_frame)
    states, actions = _dataset_pairs(env_id, dataset_id)
    start = time.perf_counter()
    options = {**_DEFAULTS, **fit_kwargs}
    policy, loss = fit(states, actions, obs_frame=obs_frame, seed=seed, fine_features=fine_features,
                       **options)
    wall = time.perf_counter() - start
    run = next_run_dir(Path(out), "bc", env_id)
    settings = _settings("bc", env_id, obs_frame, options["hidden"],
                         {"dataset": dataset_id, "final_loss": loss, "seed": seed,
                          **{k: v for k, v in options.items() if k != "hidden"}}, fine_features)
    record = record or dict(algo="bc", env=env_id, dataset=dataset_id, seed=seed, obs_frame=obs_frame)
    return _write_run(run, policy, settings, record, wall, len(states))


def _rollouts(env_id: str, env_kwargs: dict, expert_settings, learner, beta: float, episodes: int,
              seed: int, rng: np.random.Generator):
    """Fly ``episodes`` episodes, the learner (or with probability ``beta`` the expert) acting; return
    (states, expert labels, successes)."""
    from skygrip_agents import ExpertAgent

    env = gym.make(env_id, **env_kwargs)
    u = env.unwrapped
    expert = ExpertAgent(expert_settings, "state", "rates", u.control_dt)
    states, labels, successes = [], [], 0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        expert.reset(seed + i)
        done = False
        while not done:
            label = expert.act(obs)
            states.append(obs)
            labels.append(label)
            action = label if learner is None or rng.random() < beta else learner.act(obs)
            expert.applied(action)  # its observer must see what was flown, not its own proposal
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
    env.close()
    return states, labels, successes


def train_dagger(env_id: str, *, rounds: int = 6, episodes_per_round: int = 40, beta: float = 0.5,
                 seed: int = 0, obs_frame: str = "heading", env_kwargs: dict | None = None,
                 out: Path = Path("runs"), record: dict | None = None, progress: bool = False,
                 fine_features: bool = False, dataset_id: str | None = None, **fit_kwargs) -> Path:
    """DAgger with the classical expert as the teacher; returns the run folder.

    Episodes of round ``r`` use seeds ``seed + 1000 r + i`` (development seeds).
    ``dataset_id`` (a Minari dataset of the expert on ``env_id``) replaces round 0's expert
    flights: the aggregate starts from its (state, action) pairs, so round 0 is BC on it.
    ``round_log`` in ``config.yml`` lists each round's samples and the success of the
    episodes flown in it.
    """
    from skygrip_agents.settings import settings_for_env
    from skygrip_agents.training import REPORT_SEEDS, next_run_dir

    check_obs_frame(obs_frame)
    env_kwargs = dict(env_kwargs or {})
    _check_state_env(env_id, env_kwargs)
    if rounds < 1 or episodes_per_round < 1:
        raise ConfigError(f"rounds={rounds} and episodes_per_round={episodes_per_round} must be >= 1")
    if seed + 1000 * rounds + episodes_per_round >= REPORT_SEEDS:
        raise ConfigError(f"seed={seed}: DAgger's episodes would reach the report seeds ({REPORT_SEEDS} up)")
    if not 0.0 <= beta <= 1.0:
        raise ConfigError(f"beta={beta} must be in [0, 1]")
    expert_settings = settings_for_env(env_id)
    rng = np.random.default_rng(seed)
    options = {**_DEFAULTS, **fit_kwargs}
    settings = _settings("dagger", env_id, obs_frame, options["hidden"], {}, fine_features)
    states, labels, log = [], [], []
    if dataset_id is not None:
        if env_kwargs:
            raise ConfigError("DAgger from a dataset flies the dataset's own env settings; drop env_kwargs")
        data_states, data_actions = _dataset_pairs(env_id, dataset_id)
        states, labels = list(data_states), list(data_actions)
    policy, learner, loss = None, None, float("nan")
    start = time.perf_counter()
    for r in range(rounds):
        flown = 0 if r == 0 and dataset_id is not None else episodes_per_round
        successes = 0
        if flown:
            new_states, new_labels, successes = _rollouts(env_id, env_kwargs, expert_settings, learner,
                                                          beta ** r if learner is not None else 1.0,
                                                          flown, seed + 1000 * r, rng)
            states += new_states
            labels += new_labels
        policy, loss = fit(np.array(states), np.array(labels), obs_frame=obs_frame, seed=seed + r,
                           fine_features=fine_features, **options)
        learner = _InMemoryAgent(policy, obs_frame, fine_features)
        log.append({"round": r, "samples": len(states), "episodes": flown,
                    "success_flown": successes / flown if flown else None,
                    "expert_share": 1.0 if r == 0 else beta ** r, "loss": loss})
        if progress:
            source = (f"success of the episodes flown {successes}/{flown}" if flown
                      else f"dataset {dataset_id}")
            print(f"dagger {env_id} round {r}: {len(states)} samples, {source}, loss {loss:.4f}", flush=True)
    wall = time.perf_counter() - start
    run = next_run_dir(Path(out), "dagger", env_id)
    settings.update({"rounds": rounds, "episodes_per_round": episodes_per_round, "beta": beta, "seed": seed,
                     "dataset": dataset_id,
                     "env_kwargs": env_kwargs, "final_loss": loss, "round_log": log,
                     **{k: v for k, v in options.items() if k != "hidden"}})
    record = record or dict(algo="dagger", env=env_id, seed=seed, rounds=rounds,
                            episodes_per_round=episodes_per_round, beta=beta, obs_frame=obs_frame)
    return _write_run(run, policy, settings, record, wall, len(states))


class _InMemoryAgent(TorchPolicyAgent):
    """A :class:`TorchPolicyAgent` around a policy that is still in memory."""

    def __init__(self, policy, obs_frame: str, fine_features: bool = False) -> None:  # noqa: D107
        self.policy, self.settings, self.obs_frame = policy.eval(), {}, obs_frame
        self.fine_features = fine_features
        self.hold_margin = 0.0
        self._torch = _torch()
