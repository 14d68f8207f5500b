"""SkyGrip: MuJoCo aerial-manipulation environments for contactless pollination.

Importing this package registers the Gymnasium ids (``ENV_IDS``)::

    import gymnasium as gym
    import skygrip_env

    gym.register_envs(skygrip_env)
    env = gym.make("SkyGrip-Align-v0")        # or gym.make("skygrip_env:SkyGrip-Align-v0")

The names in ``__all__`` are the public API; everything else (the submodules'
internals, underscored names) may change without notice. ``robot_spec`` holds
the robot's figures and ``scene`` the farm's (flower sizes, collision groups).
"""

from __future__ import annotations

import os

# MuJoCo reads MUJOCO_GL once, at import: choose headless EGL before anything imports it,
# unless the user picked a backend.
os.environ.setdefault("MUJOCO_GL", "egl")

import importlib

# Light at import (numpy only): ids, errors, validators, figures, layout, geometry.
from skygrip_env import farm_layout, robot_spec, scene
from skygrip_env.config import ACTION_MODES, HOVER_NORMAL, HOVER_TARGET, OBS_MODES
from skygrip_env.episode import EpisodeStart, FlowerPose
from skygrip_env.errors import (
    ActionError,
    ConfigError,
    SkyGripError,
    check_bool,
    check_choice,
    check_int,
    check_range,
)
from skygrip_env.fault_randomization import DEFAULT_DISTRIBUTION as FAULT_DISTRIBUTION
from skygrip_env.fault_randomization import FAULT_GROUPS
from skygrip_env.frames import (
    FINE_FEATURES,
    OBS_FRAMES,
    FineFeatures,
    HeadingFrame,
    check_obs_frame,
    fine_features,
    heading_frame_obs,
    to_heading_frame,
    wrap_observations,
)
from skygrip_env.geometry import (
    facing_yaw,
    pollination_point,
    quat_to_mat,
    standoff_uav_pos,
    wrap_angle,
    yaw_of_quat,
    yaw_quat,
)
from skygrip_env.observation import (
    ACTION_DIM,
    MAX_MISSION_FLOWERS,
    MissionLayout,
    StateLayout,
    mission_layout,
    privileged_state,
    state_layout,
)
from skygrip_env.registration import ENV_IDS, MISSION_IDS, TASK_IDS, register_envs, supported_obs_modes

# Loaded on first use (MuJoCo, dm_control, GL): agents that only read observations never pay for them.
_LAZY = {
    "SkyGripEnv": "skygrip_env.core",
    "HoverEnv": "skygrip_env.tasks", "ApproachEnv": "skygrip_env.tasks", "AlignEnv": "skygrip_env.tasks",
    "PollinateEnv": "skygrip_env.mission",
    "CameraRig": "skygrip_env.ground_truth", "place_camera": "skygrip_env.ground_truth",
    "flower_pollination_point": "skygrip_env.ground_truth", "flower_normal": "skygrip_env.ground_truth",
    "Renderer": "skygrip_env.rendering",
    "SkyGripVectorEnv": "skygrip_env.vector_env", "VectorHeadingFrame": "skygrip_env.vector_frames",
    "VectorFineFeatures": "skygrip_env.vector_frames", "wrap_vector_observations": "skygrip_env.vector_frames",
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'skygrip_env' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__version__ = "0.3.0"
__all__ = [
    # ids and envs
    "ENV_IDS", "TASK_IDS", "MISSION_IDS", "register_envs", "supported_obs_modes", "SkyGripEnv", "HoverEnv",
    "ApproachEnv",
    "AlignEnv", "PollinateEnv",
    # N envs of one id in one process (gym.make_vec's default for every id), and its wrappers
    "SkyGripVectorEnv", "VectorHeadingFrame", "VectorFineFeatures", "wrap_vector_observations",
    "OBS_MODES", "ACTION_MODES", "HOVER_TARGET", "HOVER_NORMAL",
    # errors and the validators every part uses
    "SkyGripError", "ConfigError", "ActionError", "check_range", "check_choice", "check_int", "check_bool",
    # randomize_faults: the fault groups and the default distribution
    "FAULT_GROUPS", "FAULT_DISTRIBUTION",
    # figures of the robot and the farm
    "robot_spec", "scene", "farm_layout",
    # observation layouts (the one-flower tasks; the mission's flower slots)
    "ACTION_DIM", "StateLayout", "state_layout", "privileged_state", "MAX_MISSION_FLOWERS", "MissionLayout",
    "mission_layout",
    # heading-frame observations (a wrapper for learned policies)
    "OBS_FRAMES", "HeadingFrame", "to_heading_frame", "heading_frame_obs", "check_obs_frame",
    "FINE_FEATURES", "FineFeatures", "fine_features", "wrap_observations",
    # geometry
    "quat_to_mat", "yaw_of_quat", "yaw_quat", "wrap_angle", "facing_yaw", "standoff_uav_pos",
    "pollination_point",
    # ground truth and scene control (tools and tests; agents see observations only)
    "FlowerPose", "EpisodeStart", "CameraRig", "place_camera", "flower_pollination_point", "flower_normal",
    "Renderer",
    "__version__",
]

register_envs()
