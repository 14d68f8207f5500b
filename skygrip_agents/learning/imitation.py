"""Imitation in plain torch: an MLP state policy fitted to (state, action) pairs, and that policy as an agent.

(The ``imitation`` library pins gymnasium 0.29 and stable-baselines3 2.2, so it does
not run with this stack.) :func:`fit` regresses the actions (mean-squared error) with
the :class:`FitSettings`; :class:`TorchPolicyAgent` plays a saved ``policy.pt``
(``evaluate.py --agent torch:PATH``) on state observations. BC and DAgger, which call
them, are in :mod:`~skygrip_agents.learning.cloning`. Policies read the state vector in
the heading frame (:mod:`skygrip_env.frames`) by default.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from skygrip_agents.common.agent import SB3Predict
from skygrip_agents.common.settings import Check, Settings, integer, real, setting
from skygrip_agents.common.validation import above
from skygrip_agents.learning.networks import MLPPolicy, require_torch
from skygrip_agents.learning.policy_files import load_policy, set_settings
from skygrip_agents.learning.policy_inputs import PolicyInputs, aim_short, prepare_states
from skygrip_env import ACTION_DIM, ConfigError, state_layout
from skygrip_env import fine_features as add_fine_features

__all__ = ["FitSettings", "TorchPolicyAgent", "fit", "policy_record", "set_hold_margin"]

_STATE = state_layout("state")  # the state observation's fields


def _check_hidden(name: str, value: Any) -> None:
    if not (isinstance(value, (tuple, list)) and value):
        raise ConfigError(f"{name}={value!r} must be a non-empty tuple of layer widths")
    for i, width in enumerate(value):
        integer(1, 1 << 16)(f"{name}[{i}]", width)


@dataclass(frozen=True)
class FitSettings(Settings):
    """How :func:`fit` trains the MLP (BC, and each DAgger round)."""

    hidden: tuple[int, ...] = setting((256, 256), Check("a tuple of layer widths", _check_hidden),
                                      "the MLP's hidden layer widths")
    epochs: int = setting(60, integer(1, 100_000), "passes over the data per fit")
    batch_size: int = setting(512, integer(1, 10**7), "minibatch size")
    learning_rate: float = setting(1e-3, real(above(0.0), 1.0, "> 0 to 1"), "Adam's learning rate")
    weight_decay: float = setting(1e-5, real(0.0, 1.0), "Adam's weight decay")


def fit(states: np.ndarray, actions: np.ndarray, *, obs_frame: str = "heading", seed: int = 0,
        settings: FitSettings | None = None, policy=None, fine_features: bool = False, **options):
    """Fit a policy to (state, action) pairs (world-frame state vectors, (N, 32), or stacks of them
    with their history, (N, K, 32): :func:`~skygrip_agents.learning.policy_inputs.stack_history`);
    returns (policy, final loss).

    ``settings`` (or ``options``, its fields: ``epochs=3``) say how; ``policy`` continues training
    an existing one (its statistics are kept).
    """
    s = settings if settings is not None else FitSettings.from_mapping(options)
    torch = require_torch()
    torch.manual_seed(seed)
    x = torch.as_tensor(prepare_states(states, obs_frame, fine_features))
    y = torch.as_tensor(np.asarray(actions, dtype=np.float32))
    if x.shape[0] != y.shape[0] or x.shape[0] == 0:
        raise ConfigError(f"fit: {x.shape[0]} states and {y.shape[0]} actions; need as many, at least one")
    if policy is None:
        policy = MLPPolicy(x.shape[1], y.shape[1], s.hidden)
        policy.obs_mean.copy_(x.mean(0))
        policy.obs_std.copy_(x.std(0).clamp_min(1e-3))
    opt = torch.optim.Adam(policy.parameters(), lr=s.learning_rate, weight_decay=s.weight_decay)
    generator = torch.Generator().manual_seed(seed)
    loss = torch.tensor(0.0)
    for _ in range(s.epochs):
        order = torch.randperm(x.shape[0], generator=generator)
        for start in range(0, x.shape[0], s.batch_size):
            idx = order[start:start + s.batch_size]
            loss = torch.mean((policy(x[idx]) - y[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    return policy, float(loss.detach())


def policy_record(algo: str, env_id: str, obs_frame: str, fit_settings: FitSettings, extra: dict,
                  fine_features: bool = False, history: int = 0) -> dict[str, Any]:
    """The settings record of a BC / DAgger ``policy.pt``: what rebuilds and feeds the network
    (the network's shape, :class:`~skygrip_agents.learning.policy_inputs.PolicyInputs`), then ``extra``."""
    PolicyInputs(obs_frame=obs_frame, fine_features=fine_features, history=history)  # refuses bad values
    size = _STATE.size
    if fine_features:
        size = add_fine_features(np.zeros(size, np.float32)).size
    options = asdict(fit_settings)
    hidden = options.pop("hidden")
    return {"algo": algo, "env": env_id, "obs_mode": "state", "obs_frame": obs_frame,
            "obs_dim": size * (history + 1), "fine_features": bool(fine_features), "history": int(history),
            "act_dim": ACTION_DIM, "hidden": list(hidden), **extra, **options}


def set_hold_margin(src: Path, dst: Path, margin: float) -> None:
    """Write ``src``'s policy to ``dst`` with ``hold_margin = margin`` (m) in its record; weights unchanged."""
    PolicyInputs(hold_margin=margin)  # refuses a margin out of range
    set_settings(src, dst, hold_margin=float(margin))


class TorchPolicyAgent(SB3Predict):
    """A BC / DAgger ``policy.pt`` as an agent (``torch:PATH``), state observations.

    Give ``path``, or a ``policy`` in memory with its settings ``record`` (a DAgger learner).
    A policy with a ``history`` keeps the episode's last observations (``reset`` clears them),
    so it belongs to one env.
    """

    def __init__(self, path: Path | str | None = None, *, policy=None,
                 record: Mapping[str, Any] | None = None) -> None:
        if policy is None:
            policy, record = load_policy(Path(path))
        self.policy, self.settings = policy.eval(), dict(record or {})
        self.inputs = PolicyInputs.of(self.settings)
        self.obs_frame, self.fine_features = self.inputs.obs_frame, self.inputs.fine_features
        self.hold_margin = self.inputs.hold_margin
        self.history = self.inputs.history
        self.stateless = self.history == 0
        self._past: deque[np.ndarray] | None = None
        self._torch = require_torch()

    def reset(self, seed: int | None = None) -> None:
        self._past = None

    def act(self, obs) -> np.ndarray:
        if isinstance(obs, dict):
            raise ConfigError("this policy reads state observations (obs_mode='state')")
        obs = np.asarray(obs)
        if self.hold_margin:
            obs = aim_short(obs, self.hold_margin)
        if self.history:
            if self._past is None:  # an episode's start: its first observation stands in for the past
                self._past = deque([obs] * self.history, maxlen=self.history + 1)
            self._past.append(obs)
            state = prepare_states(np.stack(self._past)[None], self.obs_frame, self.fine_features)
        else:
            state = prepare_states(obs[None], self.obs_frame, self.fine_features)
        with self._torch.no_grad():
            return self.policy(self._torch.as_tensor(state))[0].numpy()
