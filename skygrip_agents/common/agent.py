"""What an agent is: the :class:`Agent` protocol, and the one stable-baselines3-style ``predict`` adapter.

Every agent the suite builds or scores satisfies :class:`Agent`: ``reset(seed)`` starts an
episode, ``act(obs)`` returns the action for one observation of the env it was built for.
An agent may also report what it is doing: ``fsm_state`` (its mode, a str;
:class:`ReportsMode`) and ``target_estimate`` (world xyz of the target it flies to, or None;
:class:`ReportsTarget`) and, a shield, ``override_steps`` (:class:`ReportsOverrides`); the
episode runner records each when the agent has it. A user's own agent needs nothing
more than the protocol (``--agent py:package.module:factory``).

:class:`SB3Predict` gives any agent stable-baselines3's
``predict(observation, state=None, episode_start=None, deterministic=True)``, so
``evaluate_policy`` and other SB3 tooling can drive it: one observation, or a batch of
one as a ``VecEnv`` gives it (then the action comes back batched too). A batch of more
than one is refused unless the agent is ``stateless`` (then each row is acted on in turn):
a stateful agent (the expert, the student with its track) belongs to one env.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from skygrip_env import ConfigError

__all__ = ["Agent", "ReportsMode", "ReportsOverrides", "ReportsTarget", "SB3Predict"]


@runtime_checkable
class Agent(Protocol):
    """An agent for one SkyGrip env: ``reset(seed)`` at each episode's start, then ``act(obs)`` per step."""

    def reset(self, seed: int | None = None) -> None: ...

    def act(self, obs: Any) -> np.ndarray: ...


@runtime_checkable
class ReportsMode(Protocol):
    """An agent that says what it is doing: its mode (e.g. the FSM's ``"HOLD"``)."""

    @property
    def fsm_state(self) -> str: ...


@runtime_checkable
class ReportsTarget(Protocol):
    """An agent that says where it is going: the target it flies to (world, m), or None."""

    @property
    def target_estimate(self) -> np.ndarray | None: ...


@runtime_checkable
class ReportsOverrides(Protocol):
    """An agent that overrides another's actions (a safety shield): the steps of this episode it
    flew itself, and the steps played."""

    @property
    def override_steps(self) -> int: ...

    @property
    def steps(self) -> int: ...


def _vector_of(observation: Any) -> Any:
    """The state vector of an observation (a Box's array, or a Dict's ``state`` / ``observation``)."""
    if isinstance(observation, dict):
        return observation["state" if "state" in observation else "observation"]
    return observation


def _row(observation: Any, i: int) -> Any:
    if isinstance(observation, dict):
        return {k: np.asarray(v)[i] for k, v in observation.items()}
    return np.asarray(observation)[i]


class SB3Predict:
    """Mixin: stable-baselines3's ``predict`` over the agent's ``act`` and ``reset``."""

    #: Whether ``act`` keeps no state between steps (then a batch is acted on row by row).
    stateless: bool = False

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """``(action, state)`` for one observation or a batch (see the module docstring);
        ``episode_start`` true resets the agent first. The agent's own actions are its
        deterministic ones; ``deterministic`` is accepted for SB3's signature."""
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()  # type: ignore[attr-defined]
        if np.ndim(_vector_of(observation)) != 2:
            return self.act(observation), state  # type: ignore[attr-defined]
        n = int(np.shape(_vector_of(observation))[0])
        if n != 1 and not self.stateless:
            raise ConfigError(f"predict() got a batch of {n} observations; {type(self).__name__} is "
                              "stateful: use one agent per env (batch of 1)")
        actions = [np.asarray(self.act(_row(observation, i))) for i in range(n)]  # type: ignore[attr-defined]
        return np.stack(actions), state
