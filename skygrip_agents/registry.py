"""Agents to score beside the expert, and ``make_agent``: an agent from its command-line name.

Every agent has ``reset(seed)`` and ``act(obs) -> action``. Names: ``expert``
(``expert:K=V,K=V`` sets :class:`~skygrip_agents.settings.ExpertSettings` fields),
``random``, ``zero``, ``sb3:PATH`` (a saved stable-baselines3 model;
``sb3:ALGO:PATH`` names the algorithm, else it is read from the run's ``args.yml``),
``torch:PATH`` (a BC / DAgger ``policy.pt``, :mod:`skygrip_agents.imitation`)
or ``pretrained:NAME`` (a policy shipped with the package for the env's id: ``rl``,
the best RL policy, or an algorithm; see :mod:`skygrip_agents.pretrained`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from skygrip_agents.cli import literal_value
from skygrip_agents.hold_margin import aim_short, hold_margin_of
from skygrip_env import ConfigError, check_choice, check_obs_frame, fine_features, heading_frame_obs

__all__ = ["RandomAgent", "ZeroAgent", "SB3Agent", "make_agent", "check_agent_name", "expert_overrides",
           "AGENT_NAMES", "PERCEPTIONS", "make_pretrained"]

AGENT_NAMES = ("expert", "expert:K=V,...", "random", "zero", "sb3:PATH", "torch:PATH", "pretrained:NAME")
PERCEPTIONS = ("classical", "learned")  # the expert's detectors in obs_mode="rgbd"


class RandomAgent:
    """Uniform random actions from the env's action space (seeded per episode)."""

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def reset(self, seed: int | None = None) -> None:
        self.action_space.seed(seed)

    def act(self, obs) -> np.ndarray:
        return self.action_space.sample()


class ZeroAgent:
    """All-zero actions (in rates mode: 14 N thrust, zero rates, arm centred)."""

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        return np.zeros(self.action_space.shape, dtype=np.float32)


#: What an SB3 model loads without for playing: an off-policy model's replay buffer is not rebuilt
#: (a HER buffer would need the training env; SB3 otherwise asserts "You must pass an environment").
#: Keys a saved model lacks (PPO's) are ignored.
_PLAY_ONLY = {"replay_buffer_class": None, "replay_buffer_kwargs": {}, "buffer_size": 1}


class SB3Agent:
    """A saved stable-baselines3 (or sb3-contrib ``tqc``) model, with the VecNormalize statistics beside it.

    If the ``config.yml`` beside the model (train.py's) says ``obs_frame: heading``,
    observations go through :func:`skygrip_env.heading_frame_obs` first, and with
    ``fine_features: true`` then through :func:`skygrip_env.fine_features`, as they
    did in training (the env itself stays the default one). A ``hold_margin`` (m) in it
    moves the target fed to the model that far out along the flower's normal
    (:mod:`skygrip_agents.hold_margin`; state observations only).

    ``spec`` is ``PATH`` or ``ALGO:PATH``; without ALGO it is read from the run
    folder's ``args.yml`` (written by train.py), else PPO is assumed. The statistics
    are ``vecnormalize_final.pkl`` beside ``model.zip``, else ``vecnormalize.pkl``
    (saved with ``best_model.zip``), if present (``stats=True``, the default); else
    ``stats`` names the file (``None``: no normalization). A missing or unreadable
    model raises :class:`skygrip_env.ConfigError`.
    """

    def __init__(self, spec: str, *, stats: Path | str | None | bool = True) -> None:
        try:
            import stable_baselines3  # noqa: F401
        except ImportError as exc:
            raise ConfigError(f"agent sb3:{spec} needs stable-baselines3 (pip install 'skygrip[train]')") \
                from exc

        algo, sep, path = spec.partition(":")
        if not sep or not _is_algo(algo):
            if sep and not Path(spec).exists():
                raise ConfigError(f"agent sb3:{spec}: unknown algorithm {algo!r}; "
                                  "use ppo, sac, td3, tqc, ...")
            algo, path = self._algo_from_run(Path(spec)), spec
        # stable-baselines3 also opens PATH.zip when PATH is given without its suffix.
        if not (Path(path).is_file() or Path(f"{path}.zip").is_file()):
            raise ConfigError(f"agent sb3:{spec}: no model file {path}")
        cls = _algo_class(algo, f"agent sb3:{spec}")
        try:
            self.model = cls.load(path, device="cpu", custom_objects=_PLAY_ONLY)
        except Exception as exc:  # a corrupted or foreign file: zip, JSON, pickle or torch errors
            raise ConfigError(f"agent sb3:{spec}: cannot load {path} as a {algo.upper()} model: "
                              f"{type(exc).__name__}: {exc}") from exc
        self.algo = algo.lower()
        self.obs_frame, self.fine_features, self.hold_margin = _obs_transforms_of(Path(path))
        self._normalize = None
        if stats is True:
            name = "vecnormalize_final.pkl" if Path(path).stem == "model" else "vecnormalize.pkl"
            stats = Path(path).with_name(name)
            stats = stats if stats.is_file() else None
        if stats:
            import pickle

            try:
                with open(stats, "rb") as f:
                    self._normalize = pickle.load(f)
            except Exception as exc:  # missing, truncated or not a pickle
                raise ConfigError(f"agent sb3:{spec}: cannot read the normalization statistics {stats}: "
                                  f"{type(exc).__name__}: {exc}") from exc

    @staticmethod
    def _algo_from_run(path: Path) -> str:
        args = path.with_name("args.yml")
        if args.is_file():
            import yaml

            try:
                record = yaml.safe_load(args.read_text())
            except yaml.YAMLError as exc:
                raise ConfigError(f"cannot read {args}: {exc}") from exc
            return str(record.get("algo", "ppo")) if isinstance(record, dict) else "ppo"
        return "ppo"

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        if self.hold_margin:
            if isinstance(obs, dict):
                raise ConfigError("a hold_margin applies to state observations (obs_mode='state')")
            obs = aim_short(obs, self.hold_margin)
        if self.obs_frame == "heading":
            obs = heading_frame_obs(obs, _obs_mode_of(obs))
        if self.fine_features:
            obs = fine_features(obs)
        if self._normalize is not None:
            obs = self._normalize.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=True)
        return action


def _obs_transforms_of(model_path: Path) -> tuple[str, bool, float]:
    """``(obs_frame, fine_features, hold_margin)`` of the run whose model is ``model_path`` (its
    ``config.yml``), else ``("world", False, 0.0)``."""
    config = model_path.with_name("config.yml")
    if not config.is_file():
        return "world", False, 0.0
    import yaml

    try:
        params = yaml.safe_load(config.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"cannot read {config}: {exc}") from exc
    params = params if isinstance(params, dict) else {}
    try:
        margin = hold_margin_of(params)
    except ConfigError as exc:
        raise ConfigError(f"{config}: {exc}") from exc
    return (check_obs_frame(str(params.get("obs_frame", "world"))), bool(params.get("fine_features", False)),
            margin)


def _obs_mode_of(obs) -> str:
    """The SkyGrip obs_mode of one observation, from its structure."""
    if isinstance(obs, dict):
        return "goal" if "observation" in obs else "rgbd"
    return "state"


def _is_algo(name: str) -> bool:
    import stable_baselines3 as sb3

    return name.lower() == "tqc" or isinstance(getattr(sb3, name.upper(), None), type)


def _algo_class(algo: str, what: str):
    """The model class of ``algo`` (stable-baselines3's, or sb3-contrib's for ``tqc``)."""
    from skygrip_agents.training import algo_class

    try:
        return algo_class(algo.lower())
    except ConfigError as exc:
        raise ConfigError(f"{what}: {exc} (from args.yml)") from None


def check_agent_name(name: str, env_id: str | None = None) -> str:
    """Return ``name`` if it names an agent (see :data:`AGENT_NAMES`), else raise ConfigError.

    For ``sb3:...`` the model file must exist (it is not loaded here); for
    ``pretrained:NAME`` with ``env_id`` given, the policy must be shipped for it.
    """
    if name in ("expert", "random", "zero"):
        return name
    if name.startswith("expert:"):
        expert_overrides(name)
        return name
    if name.startswith("sb3:") and len(name) > 4:
        spec = name[4:]
        _, sep, path = spec.partition(":")
        candidates = [spec, f"{spec}.zip"] + ([path, f"{path}.zip"] if sep else [])
        if not any(Path(c).is_file() for c in candidates):
            raise ConfigError(f"agent {name}: no model file {path if sep else spec}")
        return name
    if name.startswith("torch:") and len(name) > len("torch:"):
        if not Path(name[6:]).is_file():
            raise ConfigError(f"agent {name}: no policy file {name[6:]}")
        return name
    if name.startswith("pretrained:") and len(name) > len("pretrained:"):
        if env_id is not None:
            from skygrip_agents.pretrained import policy_dir

            policy_dir(env_id, name.partition(":")[2])
        return name
    raise ConfigError(f"agent {name!r} is unknown; use expert, expert:K=V,..., random, zero, sb3:PATH, "
                      "torch:PATH or pretrained:NAME")


def make_pretrained(name: str, env_id: str):
    """The shipped policy ``name`` (``rl``, an algorithm, ``bc``, ``dagger``) for ``env_id``: an
    :class:`SB3Agent`, or a :class:`~skygrip_agents.imitation.TorchPolicyAgent` for a ``policy.pt``."""
    from skygrip_agents.pretrained import policy_algo, policy_dir

    folder = policy_dir(env_id, name)
    if (folder / "policy.pt").is_file():
        from skygrip_agents.imitation import policy_agent

        return policy_agent(folder / "policy.pt")
    stats = folder / "vecnormalize.pkl"
    return SB3Agent(f"{policy_algo(folder)}:{folder / 'model.zip'}", stats=stats if stats.is_file() else None)


def expert_overrides(name: str) -> dict[str, Any]:
    """The :class:`~skygrip_agents.settings.ExpertSettings` fields an ``expert:K=V,K=V`` agent name
    sets (values read as Python literals, e.g. ``expert:camera_margin=0,solve_every=2``); ``{}``
    for plain ``expert``. A pair that is not ``K=V`` or names no field raises ConfigError."""
    if name == "expert":
        return {}
    from skygrip_agents.settings import ExpertSettings

    fields = {f.name for f in dataclasses.fields(ExpertSettings)}
    overrides: dict[str, Any] = {}
    for pair in name.partition(":")[2].split(","):
        key, sep, raw = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"agent {name!r}: {pair!r} is not K=V (expert:K=V,K=V,...)")
        if key not in fields:
            raise ConfigError(f"agent {name!r}: {key!r} is not an ExpertSettings field; "
                              f"choose from {', '.join(sorted(fields))}")
        overrides[key] = literal_value(raw)
    return overrides


def make_agent(name: str, env: gym.Env, perception: str = "classical"):
    """The agent called ``name`` for ``env``; ``perception`` is the expert's detector in obs_mode=rgbd."""
    check_agent_name(name)
    check_choice("perception", perception, PERCEPTIONS)
    if name == "random":
        return RandomAgent(env.action_space)
    if name == "zero":
        return ZeroAgent(env.action_space)
    if name == "expert" or name.startswith("expert:"):
        from skygrip_agents import ExpertAgent

        overrides = expert_overrides(name)

        unwrapped = env.unwrapped
        if hasattr(unwrapped, "num_distractors"):  # a mission (SkyGrip-Pollinate): flower after flower
            from skygrip_agents.mission import MissionExpert
            from skygrip_agents.settings import settings_for_env

            settings = settings_for_env("SkyGrip-Approach-v0", **{"standoff": unwrapped.standoff,
                                                                   "perception": perception, **overrides})
            return MissionExpert.for_env(env, settings=settings)
        return ExpertAgent.for_env(env.spec.id if env.spec else "", unwrapped.obs_mode, unwrapped.action_mode,
                                   control_dt=unwrapped.control_dt, image_size=unwrapped.image_size,
                                   **{"standoff": unwrapped.standoff, "perception": perception, **overrides})
    if name.startswith("pretrained:"):
        if env.spec is None:
            raise ConfigError(f"agent {name}: the env has no registered id to pick a shipped policy by")
        return make_pretrained(name.partition(":")[2], env.spec.id)
    if name.startswith("torch:"):
        from skygrip_agents.imitation import policy_agent

        return policy_agent(name[6:])
    return SB3Agent(name[4:])
