"""SkyGrip's agents: the classical expert (perception, FSM, MPPI, IK), the mission expert, learned
policies, and the runner that scores any of them with the 5 cm metric.

Depends on :mod:`skygrip_env`'s public API only (the names in ``skygrip_env.__all__``).
Subpackages, bottom up (each imports only those below it; ``tests/test_layers.py`` checks):

==============  ===========================================================================
``common``      the agent protocol, the settings pattern, validators, ``K=V`` parsing, seeds
``control``     the internal model, MPPI, feedback gains, disturbance observer, delay, arm IK
``perception``  detection, localization and fusion of flowers in the RGB-D images
``expert``      :class:`ExpertAgent`: settings and task presets, FSM, guidance, arm, RECOVER
``mission``     :class:`MissionExpert`: every flower of a mission, routes, the rgbd patrol
``evaluation``  the episode runner and the metric's summary (agent objects, no names)
``learning``    RL (stable-baselines3), BC, DAgger, the camera-only student, Minari, shipped policies
``registry``    ``--agent`` specs to agents; ``plots``, ``outputs``: what an evaluation draws and writes
``cli``         ``skygrip-evaluate`` and ``skygrip-train``
==============  ===========================================================================

Quick start::

    import skygrip_agents
    run = skygrip_agents.evaluate("SkyGrip-Align-v0", "expert", episodes=5, seed=0)
    print(run.summary()["success_rate"])
"""

from __future__ import annotations

from skygrip_agents.common import (
    Agent,
    ReportsMode,
    ReportsOverrides,
    ReportsTarget,
    SB3Predict,
    Settings,
    settings_table,
)
from skygrip_agents.evaluation import AgentFactory, Evaluation, run_episode, run_episodes, summarize
from skygrip_agents.expert import (
    TASK_PRESETS,
    ExpertAgent,
    ExpertSettings,
    ShieldedAgent,
    ShieldSettings,
    settings_for_env,
)
from skygrip_agents.learning import available as available_policies
from skygrip_agents.learning import pretrained_agent
from skygrip_agents.mission import ClassicalExpert, MissionExpert, MissionSettings, classical_expert
from skygrip_agents.outputs import save_outputs
from skygrip_agents.registry import AGENT_KINDS, AgentSpec, check_agent_name, evaluate, make_agent
from skygrip_agents.reports import fault_tables, headline_tables, results_page

__version__ = "0.3.0"
__all__ = [
    # agents and their settings
    "Agent", "ReportsMode", "ReportsOverrides", "ReportsTarget", "SB3Predict", "ExpertAgent", "ExpertSettings",
    "TASK_PRESETS", "ShieldedAgent", "ShieldSettings", "settings_for_env", "MissionExpert", "MissionSettings",
    "ClassicalExpert", "classical_expert", "Settings", "settings_table",
    # the registry of --agent specs
    "AGENT_KINDS", "AgentSpec", "check_agent_name", "make_agent",
    # scoring
    "AgentFactory", "Evaluation", "evaluate", "run_episode", "run_episodes", "summarize", "save_outputs",
    # shipped policies
    "available_policies", "pretrained_agent",
    # the published tables, from result files
    "fault_tables", "headline_tables", "results_page",
    "__version__",
]
