"""The agent registry: every ``--agent`` spec parsed in one place, and the agent (factory) it names.

A spec is ``KIND`` or ``KIND:ARGUMENT``:

==================  ==========================================================================
``expert``          the classical expert for the env (the mission expert on a mission);
                    ``expert:K=V,K=V`` sets :class:`~skygrip_agents.expert.ExpertSettings`
                    fields (values read as Python literals, e.g. ``expert:camera_margin=0``)
``random``          uniform random actions (seeded per episode)
``zero``            all-zero actions
``sb3:PATH``        a saved stable-baselines3 model (``sb3:ALGO:PATH`` names the algorithm)
``torch:PATH``      a BC / DAgger / student ``policy.pt``
``pretrained:NAME`` a policy shipped for the env's id (``rl``, an algorithm, ``bc``, ...)
``shielded:SPEC``   agent ``SPEC`` (any of these, rates mode) wearing the flower-safety shield
                    (:class:`~skygrip_agents.expert.ShieldedAgent`), e.g. ``shielded:pretrained:rl``
``py:MOD:FACTORY``  a user's own agent: ``FACTORY(env)`` from the importable module ``MOD``
                    (e.g. ``py:my_pkg.agents:make``) returning an :class:`~skygrip_agents.Agent`
==================  ==========================================================================

:class:`AgentSpec` is the spec as a picklable factory (``spec(env) -> agent``) that the
evaluation runner (:func:`~skygrip_agents.evaluation.run_episodes`) builds agents with,
here and in its worker processes; :func:`evaluate` scores a spec by name.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import skygrip_env
from skygrip_agents.common.agent import Agent, SB3Predict
from skygrip_agents.common.literals import literal_value
from skygrip_agents.evaluation import AgentFactory, Evaluation, run_episodes
from skygrip_agents.expert import ExpertSettings, ShieldedAgent, settings_for_env
from skygrip_agents.learning import SB3Agent, policy_agent, policy_dir, pretrained_agent
from skygrip_agents.mission import classical_expert
from skygrip_agents.perception import DETECTOR_KINDS
from skygrip_env import ConfigError, check_choice

__all__ = ["AGENT_KINDS", "AgentSpec", "RandomAgent", "ZeroAgent", "check_agent_name", "evaluate",
           "expert_overrides", "make_agent"]


class RandomAgent(SB3Predict):
    """Uniform random actions from the env's action space (seeded per episode)."""

    stateless = True

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def reset(self, seed: int | None = None) -> None:
        self.action_space.seed(seed)

    def act(self, obs) -> np.ndarray:
        return self.action_space.sample()


class ZeroAgent(SB3Predict):
    """All-zero actions (in rates mode: 14 N thrust, zero rates, arm centred)."""

    stateless = True

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        return np.zeros(self.action_space.shape, dtype=np.float32)


@dataclass(frozen=True)
class _Kind:
    """One agent kind: how it is written, whether it takes an argument, how its argument is
    checked (``check(argument, env_id)``) and how it is built (``build(argument, env, perception)``)."""

    usage: str
    takes_argument: bool
    check: Callable[[str, str | None], None]
    build: Callable[[str, gym.Env, str], Agent]


def _no_check(argument: str, env_id: str | None) -> None:
    pass


def _check_sb3(argument: str, env_id: str | None) -> None:
    _, sep, path = argument.partition(":")
    candidates = [argument, f"{argument}.zip"] + ([path, f"{path}.zip"] if sep else [])
    if not any(Path(c).is_file() for c in candidates):
        raise ConfigError(f"agent sb3:{argument}: no model file {path if sep else argument}")


def _check_torch(argument: str, env_id: str | None) -> None:
    if not Path(argument).is_file():
        raise ConfigError(f"agent torch:{argument}: no policy file {argument}")


def _check_pretrained(argument: str, env_id: str | None) -> None:
    if env_id is not None:
        policy_dir(env_id, argument)  # an unknown name lists the shipped ones


def _py_parts(argument: str) -> tuple[str, str]:
    module, sep, factory = argument.rpartition(":")
    if not sep or not module or not factory:
        raise ConfigError(f"agent py:{argument}: expected py:MODULE:FACTORY (e.g. py:my_pkg.agents:make)")
    return module, factory


def _check_py(argument: str, env_id: str | None) -> None:
    _py_factory(argument)


def _py_factory(argument: str) -> Callable[[gym.Env], Any]:
    module_name, name = _py_parts(argument)
    try:
        module = importlib.import_module(module_name)  # the user's module, named on the command line
    except ImportError as exc:
        raise ConfigError(f"agent py:{argument}: cannot import {module_name}: {exc}") from exc
    factory = getattr(module, name, None)
    if not callable(factory):
        raise ConfigError(f"agent py:{argument}: {module_name} has no callable {name!r}")
    return factory


def _build_py(argument: str, env: gym.Env, perception: str) -> Agent:
    agent = _py_factory(argument)(env)
    if not isinstance(agent, Agent):
        raise ConfigError(f"agent py:{argument}: {type(agent).__name__} is not an agent; it needs "
                          "reset(seed) and act(obs) (skygrip_agents.Agent)")
    return agent


def _build_pretrained(argument: str, env: gym.Env, perception: str) -> Agent:
    if env.spec is None:
        raise ConfigError(f"agent pretrained:{argument}: the env has no registered id to pick a shipped "
                          "policy by")
    return pretrained_agent(argument, env.spec.id)


def _check_shielded(argument: str, env_id: str | None) -> None:
    kind, inner = _parse(argument)
    if kind == "shielded":
        raise ConfigError(f"agent shielded:{argument}: one shield is enough")
    AGENT_KINDS[kind].check(inner, env_id)


def _build_shielded(argument: str, env: gym.Env, perception: str) -> Agent:
    unwrapped = env.unwrapped
    if isinstance(unwrapped, skygrip_env.PollinateEnv):
        raise ConfigError(f"agent shielded:{argument}: the shield guards one flower's task (Hover, Approach, "
                          "Align); the mission expert keeps its own clearance")
    expert = settings_for_env(env.spec.id if env.spec else "", standoff=unwrapped.standoff, perception=perception)
    return ShieldedAgent(make_agent(argument, env, perception), expert, unwrapped.obs_mode, unwrapped.action_mode,
                         unwrapped.control_dt, unwrapped.image_size)


#: Every agent kind, in the order the choices are listed.
AGENT_KINDS: dict[str, _Kind] = {
    "expert": _Kind("expert | expert:K=V,...", False,
                    lambda argument, env_id: expert_overrides(f"expert:{argument}" if argument else "expert"),
                    lambda argument, env, perception: classical_expert(
                        env, perception, **expert_overrides(f"expert:{argument}" if argument else "expert"))),
    "random": _Kind("random", False, _no_check, lambda argument, env, perception: RandomAgent(env.action_space)),
    "zero": _Kind("zero", False, _no_check, lambda argument, env, perception: ZeroAgent(env.action_space)),
    "sb3": _Kind("sb3:PATH", True, _check_sb3, lambda argument, env, perception: SB3Agent(argument)),
    "torch": _Kind("torch:PATH", True, _check_torch, lambda argument, env, perception: policy_agent(argument)),
    "pretrained": _Kind("pretrained:NAME", True, _check_pretrained, _build_pretrained),
    "shielded": _Kind("shielded:SPEC", True, _check_shielded, _build_shielded),
    "py": _Kind("py:MODULE:FACTORY", True, _check_py, _build_py),
}


def _parse(spec: str) -> tuple[str, str]:
    """``(kind, argument)`` of an agent spec; ConfigError listing the choices for an unknown one."""
    kind, sep, argument = spec.partition(":") if isinstance(spec, str) else ("", "", "")
    entry = AGENT_KINDS.get(kind)
    if entry is None or (entry.takes_argument and not argument) or (sep and not argument):
        choices = ", ".join(k.usage for k in AGENT_KINDS.values())
        raise ConfigError(f"agent {spec!r} is unknown; use {choices}")
    return kind, argument


def check_agent_name(spec: str, env_id: str | None = None) -> str:
    """Return ``spec`` if it names an agent (see the module docstring), else raise ConfigError.

    For ``sb3:`` / ``torch:`` the file must exist (it is not loaded here); for ``pretrained:NAME``
    with ``env_id`` given, the policy must be shipped for it; for ``py:`` the factory must import.
    """
    kind, argument = _parse(spec)
    AGENT_KINDS[kind].check(argument, env_id)
    return spec


def expert_overrides(spec: str) -> dict[str, Any]:
    """The :class:`~skygrip_agents.expert.ExpertSettings` fields an ``expert:K=V,K=V`` spec sets (values
    read as Python literals, e.g. ``expert:camera_margin=0,solve_every=2``); ``{}`` for plain
    ``expert``. A pair that is not ``K=V`` or names no field raises ConfigError."""
    if spec == "expert":
        return {}
    fields = set(ExpertSettings.field_names())
    overrides: dict[str, Any] = {}
    for pair in spec.partition(":")[2].split(","):
        key, sep, raw = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"agent {spec!r}: {pair!r} is not K=V (expert:K=V,K=V,...)")
        if key not in fields:
            raise ConfigError(f"agent {spec!r}: {key!r} is not an ExpertSettings field; "
                              f"choose from {', '.join(sorted(fields))}")
        overrides[key] = literal_value(raw)
    return overrides


def make_agent(spec: str, env: gym.Env, perception: str = "classical") -> Agent:
    """The agent ``spec`` names, for ``env``; ``perception`` is the expert's detector in obs_mode=rgbd."""
    kind, argument = _parse(spec)
    check_choice("perception", perception, DETECTOR_KINDS)
    AGENT_KINDS[kind].check(argument, None)
    return AGENT_KINDS[kind].build(argument, env, perception)


@dataclass(frozen=True)
class AgentSpec:
    """An agent spec as a picklable :class:`~skygrip_agents.evaluation.AgentFactory`: ``spec(env)`` is
    :func:`make_agent` of ``name`` (and the expert's ``perception``)."""

    name: str
    perception: str = "classical"

    def __post_init__(self) -> None:
        _parse(self.name)
        check_choice("perception", self.perception, DETECTOR_KINDS)

    def __call__(self, env: gym.Env) -> Agent:
        return make_agent(self.name, env, self.perception)


def evaluate(env_id: str, agent: str | AgentFactory = "expert", episodes: int = 100, seed: int = 0,
             env_kwargs: dict[str, Any] | None = None, *, perception: str = "classical", workers: int = 1,
             video: bool = False, progress: bool = False) -> Evaluation:
    """Score ``agent`` (a spec, see the module docstring, or an :class:`~skygrip_agents.evaluation.AgentFactory`)
    on ``env_id`` with the 5 cm metric: :func:`~skygrip_agents.evaluation.run_episodes` on episodes
    ``seed`` .. ``seed + episodes - 1``. A spec is checked against ``env_id`` before anything runs."""
    if isinstance(agent, str):
        check_agent_name(agent, env_id)  # a shipped policy's name is checked against env_id here
        agent = AgentSpec(agent, perception)
    return run_episodes(env_id, agent, episodes, seed, env_kwargs, workers=workers, video=video,
                        progress=progress)
