"""The classical expert: perception -> the one-flower FSM -> MPPI (UAV) + IK (arm).

* :class:`ExpertAgent` (:mod:`~skygrip_agents.expert.agent`) wires the parts;
* :class:`ExpertSettings` and the per-task presets :data:`TASK_PRESETS`
  (:mod:`~skygrip_agents.expert.settings`; :func:`settings_for_env`);
* the FSM (:mod:`~skygrip_agents.expert.fsm`): a pure :func:`transition` over frozen values;
* guidance (:mod:`~skygrip_agents.expert.guidance`): goals, references and the FSM's inputs
  from the standoff geometry;
* the arm's command (:mod:`~skygrip_agents.expert.arm`);
* RECOVER's reflex (:mod:`~skygrip_agents.expert.recover`): the level climb outside MPPI and
  the arm's swing aside;
* the shield (:mod:`~skygrip_agents.expert.shield`): the clearance check and the climb, worn by
  any rates-mode agent (:class:`ShieldedAgent`, ``--agent shielded:SPEC``).
"""

from __future__ import annotations

from skygrip_agents.expert.agent import ExpertAgent
from skygrip_agents.expert.arm import INTEGRAL_LIMIT, ArmController
from skygrip_agents.expert.fsm import (
    FlowerFSM,
    FSMConfig,
    FSMConfigError,
    FSMInputError,
    FSMInputs,
    FSMState,
    Mode,
    Transition,
    transition,
)
from skygrip_agents.expert.guidance import (
    ARM_HANG,
    WEIGHT,
    Guidance,
    Standoff,
    Target,
    ee_above,
    flower_surface,
    push_toward,
)
from skygrip_agents.expert.recover import CLIMB_DONE, RecoverReflex
from skygrip_agents.expert.settings import TASK_PRESETS, ExpertSettings, preset_for_env, settings_for_env
from skygrip_agents.expert.shield import ShieldedAgent, ShieldSettings, keepout_clearance

__all__ = [
    "ARM_HANG", "CLIMB_DONE", "INTEGRAL_LIMIT", "TASK_PRESETS", "WEIGHT", "ArmController", "ExpertAgent",
    "ExpertSettings", "FSMConfig", "FSMConfigError", "FSMInputError", "FSMInputs", "FSMState", "FlowerFSM",
    "Guidance", "Mode", "RecoverReflex", "ShieldSettings", "ShieldedAgent", "Standoff", "Target", "Transition",
    "ee_above", "flower_surface", "keepout_clearance", "preset_for_env", "push_toward", "settings_for_env",
    "transition",
]
