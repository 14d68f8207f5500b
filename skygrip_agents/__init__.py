"""SkyGrip agents: the classical expert (MPPI + mission FSM + arm IK + perception).

Depends on :mod:`skygrip_env`'s public API only (the names in ``skygrip_env.__all__``).
"""

from skygrip_agents.expert import ExpertAgent
from skygrip_agents.settings import TASK_PRESETS, ExpertSettings, settings_for_env

__all__ = ["TASK_PRESETS", "ExpertAgent", "ExpertSettings", "settings_for_env"]
