"""Agents from files: a ``policy.pt`` (BC, DAgger, the camera-only student) or a shipped policy.

What the agent registry (``torch:PATH``, ``pretrained:NAME``) builds.
"""

from __future__ import annotations

from pathlib import Path

from skygrip_agents.learning.imitation import TorchPolicyAgent
from skygrip_agents.learning.networks import require_torch
from skygrip_agents.learning.policy_files import load_policy
from skygrip_agents.learning.pretrained import TORCH_MODEL, policy_algo, policy_dir
from skygrip_agents.learning.sb3 import SB3Agent
from skygrip_agents.learning.student.agent import StudentAgent

__all__ = ["policy_agent", "pretrained_agent"]


def policy_agent(path: Path | str) -> TorchPolicyAgent | StudentAgent:
    """The agent of a ``policy.pt`` (``torch:PATH``): a :class:`~skygrip_agents.learning.TorchPolicyAgent`
    (BC, DAgger; state observations) or a :class:`~skygrip_agents.learning.student.StudentAgent` (rgbd)."""
    policy, settings = load_policy(Path(path))
    if settings.get("policy") == "cnn":
        require_torch().set_num_threads(1)  # as StudentAgent(path) does: one core per evaluation worker
        return StudentAgent(policy=policy, settings=settings)
    return TorchPolicyAgent(policy=policy, record=settings)


def pretrained_agent(name: str, env_id: str) -> SB3Agent | TorchPolicyAgent | StudentAgent:
    """The shipped policy ``name`` (``rl``, an algorithm, ``bc``, ``dagger``, ``student``) for ``env_id``:
    an :class:`~skygrip_agents.learning.SB3Agent`, or the agent of its ``policy.pt``."""
    folder = policy_dir(env_id, name)
    if (folder / TORCH_MODEL).is_file():
        return policy_agent(folder / TORCH_MODEL)
    stats = folder / "vecnormalize.pkl"
    return SB3Agent(f"{policy_algo(folder)}:{folder / 'model.zip'}", stats=stats if stats.is_file() else None)
