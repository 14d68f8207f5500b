"""The learned policies' files: ``policy.pt`` (the weights, with the observation statistics, and a
settings record) for BC, DAgger and the camera-only student.

The record holds what rebuilds the network (``obs_dim``, ``act_dim``, ``hidden``; ``policy:
cnn`` with ``track`` and ``controller`` for the student), what it is fed
(:class:`~skygrip_agents.learning.policy_inputs.PolicyInputs`; the student's
:class:`~skygrip_agents.learning.student.StudentSettings`) and how it was trained.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skygrip_agents.learning.networks import CNNPolicy, MLPPolicy, require_torch
from skygrip_env import ConfigError

__all__ = ["load_policy", "save_policy", "set_settings"]


def save_policy(path: Path, policy, settings: dict[str, Any]) -> None:
    """``policy.pt``: weights (with the observation statistics) and ``settings`` (written atomically)."""
    torch = require_torch()
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"state_dict": policy.state_dict(), "settings": dict(settings)}, tmp)
    tmp.replace(path)


def load_policy(path: Path):
    """(policy, settings record) from a ``policy.pt``; a missing or damaged file raises ConfigError."""
    torch = require_torch()
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no policy file {path}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        settings = dict(blob["settings"])
        if settings.get("policy") == "cnn":  # the camera-only student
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


def set_settings(src: Path, dst: Path, **values) -> None:
    """Write ``src``'s policy to ``dst`` (atomically) with ``values`` in its settings; weights unchanged."""
    torch = require_torch()
    blob = torch.load(Path(src), map_location="cpu", weights_only=True)
    blob = {**blob, "settings": {**blob["settings"], **values}}
    tmp = Path(dst).with_name(Path(dst).name + ".tmp")
    torch.save(blob, tmp)
    tmp.replace(dst)
