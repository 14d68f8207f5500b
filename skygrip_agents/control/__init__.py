"""The vehicle's control: the planner's internal model, MPPI, its feedback gains, the disturbance
observer, the command-delay estimate and the arm's inverse kinematics.

Plain numpy and numba (no gymnasium, no torch): the expert's flight control, testable alone.

* :mod:`~skygrip_agents.control.quad_model` - the internal model (state layout, parameters, a plant);
* :mod:`~skygrip_agents.control.mppi_kernels` - its numba kernels (model step, adjoint, cost);
* :class:`MPPI` with :class:`MPPISettings` / :class:`MPPICost` - sampling MPC through the rates interface;
* :mod:`~skygrip_agents.control.feedback` - Feedback-MPPI's local gain;
* :class:`DisturbanceObserver` - the external force (wind) the model does not know;
* :class:`CommandDelay` - how late commands land, and the state they land on;
* :mod:`~skygrip_agents.control.ik` - the 2R arm's IK and the UAV / arm split of a target.
"""

from __future__ import annotations

from skygrip_agents.control import feedback, ik, mppi_kernels
from skygrip_agents.control.delay import MODEL_LAG_STEPS, CommandDelay
from skygrip_agents.control.disturbance import DisturbanceObserver
from skygrip_agents.control.ik import (
    IKError,
    IKResult,
    arm_correction,
    forward_kinematics,
    solve_ik,
    split_target,
)
from skygrip_agents.control.mppi import MPPI, plate_clearance_along
from skygrip_agents.control.mppi_settings import MPPIConfigError, MPPICost, MPPISettings
from skygrip_agents.control.quad_model import (
    CONTROL_DIM,
    HOVER_ACTION,
    STATE_DIM,
    QuadModel,
    lagged_thrust,
    model_params,
)

__all__ = [
    "CONTROL_DIM", "HOVER_ACTION", "MODEL_LAG_STEPS", "MPPI", "STATE_DIM", "CommandDelay", "DisturbanceObserver",
    "IKError", "IKResult", "MPPIConfigError", "MPPICost", "MPPISettings", "QuadModel", "arm_correction",
    "feedback", "forward_kinematics", "ik", "lagged_thrust", "model_params", "mppi_kernels",
    "plate_clearance_along", "solve_ik", "split_target",
]
