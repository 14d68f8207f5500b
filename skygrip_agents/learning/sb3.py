"""stable-baselines3 models as agents: a saved model (with its VecNormalize statistics) played on the env.

stable-baselines3 (and sb3-contrib, for TQC and the recurrent PPO, ``ppo_lstm``) are the ``train``
extra: imported on first use.
"""

from __future__ import annotations

import pickle
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from skygrip_agents.common.agent import SB3Predict
from skygrip_agents.learning.policy_inputs import PolicyInputs, aim_short
from skygrip_agents.learning.recipes import check_frame_stack
from skygrip_env import ConfigError, fine_features, heading_frame_obs

__all__ = ["ALGOS", "SB3Agent", "SB3Model", "algo_class"]

ALGOS = ("ppo", "sac", "td3", "tqc", "ppo_lstm")  # tqc and ppo_lstm (RecurrentPPO, rl-zoo's name): sb3-contrib
_CONTRIB = {"tqc": "TQC", "ppo_lstm": "RecurrentPPO"}

#: What an SB3 model loads without for playing: an off-policy model's replay buffer is not rebuilt
#: (a HER buffer would need the training env; SB3 otherwise asserts "You must pass an environment").
#: Keys a saved model lacks (PPO's) are ignored.
_PLAY_ONLY = {"replay_buffer_class": None, "replay_buffer_kwargs": {}, "buffer_size": 1}


def algo_class(algo: str):
    """The stable-baselines3 (or sb3-contrib, for ``tqc`` and ``ppo_lstm``) class of ``algo``."""
    if algo in _CONTRIB:
        try:
            import sb3_contrib  # optional (the train extra)
        except ImportError as exc:
            raise ConfigError(f"algo={algo!r} needs sb3-contrib (pip install sb3-contrib)") from exc
        return getattr(sb3_contrib, _CONTRIB[algo])
    import stable_baselines3 as sb3  # optional (the train extra)

    cls = getattr(sb3, algo.upper(), None)  # any stable-baselines3 algorithm loads (a2c, ddpg, ...)
    if not isinstance(cls, type):
        raise ConfigError(f"algo={algo!r} is not allowed; choose one of {list(ALGOS)} "
                          "or another stable-baselines3 algorithm")
    return cls


class SB3Agent(SB3Predict):
    """A saved stable-baselines3 (or sb3-contrib ``tqc``) model, with the VecNormalize statistics beside it.

    The ``config.yml`` beside the model (train.py's) sets what the model is fed
    (:class:`~skygrip_agents.learning.policy_inputs.PolicyInputs`): ``obs_frame: heading`` sends
    observations through :func:`skygrip_env.heading_frame_obs` first, ``fine_features: true``
    then through :func:`skygrip_env.fine_features`, as in training (the env itself stays the
    default one); a ``hold_margin`` (m) moves the target fed to the model that far out along
    the flower's normal (state observations only); ``frame_stack: N`` feeds it the last N
    normalized observations, the current one last and zeros before the episode's start, as
    stable-baselines3's ``VecFrameStack`` did in training (the agent then keeps them: one env).
    A recurrent model (``ppo_lstm``) keeps its LSTM state over the episode (``reset`` clears it).

    ``spec`` is ``PATH`` or ``ALGO:PATH``; without ALGO it is read from the run
    folder's ``args.yml`` (written by train.py), else PPO is assumed. The statistics
    are ``vecnormalize_final.pkl`` beside ``model.zip``, else ``vecnormalize.pkl``
    (saved with ``best_model.zip``), if present (``stats=True``, the default); else
    ``stats`` names the file (``None``: no normalization). A missing or unreadable
    model raises :class:`skygrip_env.ConfigError`.
    """

    stateless = True

    def __init__(self, spec: str, *, stats: Path | str | None | bool = True) -> None:
        try:
            import stable_baselines3  # noqa: F401  (optional: the train extra)
        except ImportError as exc:
            raise ConfigError(f"agent sb3:{spec} needs stable-baselines3 (pip install 'skygrip[train]')") \
                from exc

        algo, sep, path = spec.partition(":")
        if not sep or not _is_algo(algo):
            if sep and not Path(spec).exists():
                raise ConfigError(f"agent sb3:{spec}: unknown algorithm {algo!r}; "
                                  "use ppo, sac, td3, tqc, ...")
            algo, path = _algo_from_run(Path(spec)), spec
        # stable-baselines3 also opens PATH.zip when PATH is given without its suffix.
        if not (Path(path).is_file() or Path(f"{path}.zip").is_file()):
            raise ConfigError(f"agent sb3:{spec}: no model file {path}")
        try:
            cls = algo_class(algo.lower())
        except ConfigError as exc:
            raise ConfigError(f"agent sb3:{spec}: {exc} (from args.yml)") from None
        try:
            self.model = cls.load(path, device="cpu", custom_objects=_PLAY_ONLY)
        except Exception as exc:  # a corrupted or foreign file: zip, JSON, pickle or torch errors
            raise ConfigError(f"agent sb3:{spec}: cannot load {path} as a {algo.upper()} model: "
                              f"{type(exc).__name__}: {exc}") from exc
        self.algo = algo.lower()
        self.inputs = _inputs_of(Path(path))
        self.obs_frame, self.fine_features = self.inputs.obs_frame, self.inputs.fine_features
        self.hold_margin = self.inputs.hold_margin
        self.frame_stack = _frame_stack_of(Path(path))
        self.recurrent = self.algo == "ppo_lstm"
        self.stateless = self.frame_stack == 1 and not self.recurrent
        self._frames: deque[np.ndarray] | None = None
        self._lstm_state, self._episode_start = None, True
        self._normalize = None
        if stats is True:
            name = "vecnormalize_final.pkl" if Path(path).stem == "model" else "vecnormalize.pkl"
            stats = Path(path).with_name(name)
            stats = stats if stats.is_file() else None
        if stats:
            try:
                with open(stats, "rb") as f:
                    self._normalize = pickle.load(f)
            except Exception as exc:  # missing, truncated or not a pickle
                raise ConfigError(f"agent sb3:{spec}: cannot read the normalization statistics {stats}: "
                                  f"{type(exc).__name__}: {exc}") from exc

    def reset(self, seed: int | None = None) -> None:
        self._frames = None
        self._lstm_state, self._episode_start = None, True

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
        if self.frame_stack > 1:
            obs = np.asarray(obs, dtype=np.float32)
            if self._frames is None:  # an episode's start: zeros before its first observation
                self._frames = deque([np.zeros_like(obs)] * self.frame_stack, maxlen=self.frame_stack)
            self._frames.append(obs)
            obs = np.concatenate(self._frames, axis=-1)
        # a recurrent model's LSTM state comes back in the state (None for the others)
        action, self._lstm_state = self.model.predict(obs, state=self._lstm_state, deterministic=True,
                                                      episode_start=np.array([self._episode_start]))
        self._episode_start = False
        return action


@dataclass(frozen=True)
class SB3Model:
    """A picklable factory of :class:`SB3Agent` (an :class:`~skygrip_agents.evaluation.AgentFactory`):
    the model ``spec`` (``PATH`` or ``ALGO:PATH``) and its ``stats`` (see :class:`SB3Agent`)."""

    spec: str
    stats: str | None | bool = True
    name: str = ""

    def __call__(self, env: gym.Env) -> SB3Agent:
        return SB3Agent(self.spec, stats=self.stats)


def _read_yaml(path: Path):
    import yaml  # the train extra

    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from exc


def _algo_from_run(path: Path) -> str:
    """The algorithm in the run folder's ``args.yml`` beside ``path``, else ``"ppo"``."""
    args = path.with_name("args.yml")
    record = _read_yaml(args) if args.is_file() else None
    return str(record.get("algo", "ppo")) if isinstance(record, dict) else "ppo"


def _inputs_of(model_path: Path) -> PolicyInputs:
    """The :class:`PolicyInputs` in the ``config.yml`` beside ``model_path`` (defaults without one)."""
    config = model_path.with_name("config.yml")
    if not config.is_file():
        return PolicyInputs()
    params = _read_yaml(config)
    try:
        return PolicyInputs.of(params if isinstance(params, dict) else {})
    except ConfigError as exc:
        raise ConfigError(f"{config}: {exc}") from exc


def _frame_stack_of(model_path: Path) -> int:
    """The ``frame_stack`` in the ``config.yml`` beside ``model_path`` (1 without one)."""
    config = model_path.with_name("config.yml")
    params = _read_yaml(config) if config.is_file() else None
    value = params.get("frame_stack", 1) if isinstance(params, dict) else 1
    try:
        return check_frame_stack(value)
    except ConfigError as exc:
        raise ConfigError(f"{config}: {exc}") from exc


def _obs_mode_of(obs) -> str:
    """The SkyGrip obs_mode of one observation, from its structure."""
    if isinstance(obs, dict):
        return "goal" if "observation" in obs else "rgbd"
    return "state"


def _is_algo(name: str) -> bool:
    import stable_baselines3 as sb3  # the train extra

    return name.lower() in _CONTRIB or isinstance(getattr(sb3, name.upper(), None), type)
