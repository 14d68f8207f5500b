"""Learning: RL baselines (stable-baselines3), imitation of the expert (BC, DAgger, the camera-only
student), Minari demonstrations, checkpoint selection and the shipped policies.

* policy files and run folders: :mod:`~skygrip_agents.learning.policy_files`,
  :mod:`~skygrip_agents.learning.runs`; what a state policy is fed:
  :mod:`~skygrip_agents.learning.policy_inputs` (heading frame, fine features, history, hold margin);
* networks: :mod:`~skygrip_agents.learning.networks` (torch, loaded on first use);
* stable-baselines3: :mod:`~skygrip_agents.learning.sb3` (a saved model as an agent),
  :mod:`~skygrip_agents.learning.recipes` (the packaged hyperparameters),
  :mod:`~skygrip_agents.learning.training` (``train``), :mod:`~skygrip_agents.learning.vector`
  (SB3 on the batched vector env), :mod:`~skygrip_agents.learning.callbacks`,
  :mod:`~skygrip_agents.learning.selection` (the model picked on development seeds);
* imitation: :mod:`~skygrip_agents.learning.imitation` (the MLP's fit, its agent),
  :mod:`~skygrip_agents.learning.cloning` (BC, DAgger), :mod:`~skygrip_agents.learning.student`,
  :mod:`~skygrip_agents.learning.demos` (Minari);
* shipped policies: :mod:`~skygrip_agents.learning.pretrained` and
  :mod:`~skygrip_agents.learning.loaders` (their agents); ``pretrained`` is that module (its
  ``POLICIES`` is the folder every function reads at call time).

torch, stable-baselines3 and Minari are optional (the ``train`` and ``data`` extras). The
modules that subclass stable-baselines3's classes (``training``, ``callbacks``, ``vector``) load on first
use of their names here; the others import the heavy packages inside the functions that need them.
"""

from __future__ import annotations

import importlib

from skygrip_agents.learning import pretrained
from skygrip_agents.learning.cloning import DaggerSettings, train_bc, train_dagger
from skygrip_agents.learning.demos import INFO_KEYS, collect_demos, load_demos, require_minari
from skygrip_agents.learning.imitation import FitSettings, TorchPolicyAgent, fit, policy_record, set_hold_margin
from skygrip_agents.learning.loaders import policy_agent, pretrained_agent
from skygrip_agents.learning.networks import CNNPolicy, MLPPolicy, check_controller, require_torch
from skygrip_agents.learning.policy_files import load_policy, save_policy, set_settings
from skygrip_agents.learning.policy_inputs import (
    MAX_HISTORY,
    MAX_HOLD_MARGIN,
    PolicyInputs,
    aim_short,
    prepare_states,
    stack_history,
)
from skygrip_agents.learning.pretrained import (
    ALIASES,
    POLICIES,
    TORCH_MODEL,
    available,
    policy_algo,
    policy_dir,
    read_index,
)
from skygrip_agents.learning.recipes import (
    RECIPES,
    RUN_KEYS,
    load_hyperparams,
    parse_policy_kwargs,
    parse_schedule,
    recipe_path,
)
from skygrip_agents.learning.runs import checkpoints, latest_checkpoint, next_run_dir, write_records
from skygrip_agents.learning.sb3 import ALGOS, SB3Agent, SB3Model, algo_class
from skygrip_agents.learning.selection import candidates, select_checkpoint

# Loaded on first use: these modules subclass stable-baselines3's classes (the train extra).
_LAZY = {
    "EVAL_SEED_OFFSET": "training", "VEC_ENVS": "training", "build_model": "training", "train": "training",
    "SB3VectorEnv": "vector", "make_training_env": "vector",
    "CURRICULUM_KEYS": "callbacks", "ProgressCallback": "callbacks", "SaveNormalizeWithBest": "callbacks",
    "StartSpreadCurriculum": "callbacks", "SyncNormalizeEval": "callbacks", "check_curriculum": "callbacks",
    "WallClock": "callbacks",
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"skygrip_agents.learning.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'skygrip_agents.learning' has no attribute {name!r}")


__all__ = [
    *_LAZY,
    "ALGOS", "ALIASES", "INFO_KEYS", "MAX_HISTORY", "MAX_HOLD_MARGIN", "POLICIES", "RECIPES", "RUN_KEYS", "TORCH_MODEL",
    "CNNPolicy", "DaggerSettings", "FitSettings", "MLPPolicy", "PolicyInputs", "SB3Agent", "SB3Model",
    "TorchPolicyAgent", "aim_short", "algo_class", "available", "candidates", "check_controller", "checkpoints",
    "collect_demos", "fit", "latest_checkpoint", "load_demos", "load_hyperparams", "load_policy", "next_run_dir",
    "parse_policy_kwargs", "parse_schedule", "policy_agent", "policy_algo", "policy_dir", "policy_record",
    "prepare_states", "stack_history",
    "pretrained", "pretrained_agent", "read_index", "recipe_path", "require_minari", "require_torch", "save_policy",
    "select_checkpoint", "set_hold_margin", "set_settings", "train_bc", "train_dagger", "write_records",
]
