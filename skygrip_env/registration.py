"""Gymnasium registration of the SkyGrip ids (string entry points: lazy imports).

Importing :mod:`skygrip_env` calls :func:`register_envs`, as ale-py, minigrid and
highway-env do, so both of these work::

    import gymnasium as gym
    import skygrip_env
    gym.register_envs(skygrip_env)           # a no-op that tells linters the import is used
    env = gym.make("SkyGrip-Align-v0")

    env = gym.make("skygrip_env:SkyGrip-Align-v0")   # Gymnasium imports skygrip_env first

and rl-zoo's ``--gym-packages skygrip_env`` imports it the same way. Each id's
``vector_entry_point`` is :class:`~skygrip_env.vector_env.SkyGripVectorEnv`, so
``gym.make_vec(id, num_envs)`` batches the envs in one process.
"""

from __future__ import annotations

#: id -> (entry point, max_episode_steps at 50 Hz; None: the env truncates itself).
ENV_SPECS: dict[str, tuple[str, int | None]] = {
    "SkyGrip-Hover-v0": ("skygrip_env.tasks:HoverEnv", 500),
    "SkyGrip-Approach-v0": ("skygrip_env.tasks:ApproachEnv", 1000),
    "SkyGrip-Align-v0": ("skygrip_env.tasks:AlignEnv", 400),
    # The mission's time limit scales with its num_flowers: the env truncates itself.
    "SkyGrip-Pollinate-v0": ("skygrip_env.mission:PollinateEnv", None),
}
ENV_IDS = tuple(ENV_SPECS)
#: The one-flower tasks (one target per episode; every obs mode).
TASK_IDS = ENV_IDS[:3]
#: The missions (several targets per episode).
MISSION_IDS = ENV_IDS[3:]


def supported_obs_modes(env_id: str) -> tuple[str, ...]:
    """The ``obs_mode`` values ``env_id`` accepts (a mission has no single goal: no "goal")."""
    if env_id not in ENV_SPECS:
        raise ValueError(f"unknown env id {env_id!r}; known: {list(ENV_SPECS)}")
    return ("state", "rgbd") if env_id in MISSION_IDS else ("state", "rgbd", "goal")


def register_envs() -> None:
    """Register every SkyGrip id with Gymnasium (idempotent)."""
    import gymnasium

    for env_id, (entry_point, steps) in ENV_SPECS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, max_episode_steps=steps,
                               vector_entry_point=vector_entry_point(env_id))


def vector_entry_point(env_id: str) -> str:
    """The id's ``vector_entry_point``: :class:`~skygrip_env.vector_env.SkyGripVectorEnv` through a
    factory named after the task (``skygrip_env.vector_env:approach`` for SkyGrip-Approach-v0)."""
    return f"skygrip_env.vector_env:{env_id.split('-')[1].lower()}"
