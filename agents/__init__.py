"""SkyGrip agents: the classical expert (MPPI + mission FSM + arm IK + perception).

Depends on :mod:`skygrip_env`'s public API only.
"""

from skygrip_agents.expert import ExpertAgent, ExpertSettings

__all__ = ["ExpertAgent", "ExpertSettings"]
