"""A camera-only student distilled from the expert with DAgger, the expert as a privileged teacher.

The student sees what a deployed robot sees, the ``obs_mode="rgbd"`` observation: the arm
camera's RGB and metric depth and the state *without* the target.

* :mod:`~skygrip_agents.learning.student.preprocess` - what the network sees;
* the network, :func:`~skygrip_agents.learning.networks.CNNPolicy` - perception (a CNN with a
  spatial softmax) and control (an MLP, or a fixed BC / DAgger state policy);
* :class:`StudentAgent` (:mod:`~skygrip_agents.learning.student.agent`) - the trained student
  flying: a world-frame track of the target and, from its :class:`StudentSettings`, the
  clearance reflex and the track check;
* :mod:`~skygrip_agents.learning.student.reflexes` - its hand-written actions (climb, brake,
  look around) and the plate's depth clearance;
* :func:`train_student` (:mod:`~skygrip_agents.learning.student.training`) - DAgger with
  :class:`StudentTraining`.

(A first version with one head on shared features, trained end to end on the actions, got
worse as the student took over; ``docs/changelog.md`` has the figures.) Runs: ``train.py
--algo student --env SkyGrip-Align-v0`` writes ``runs/student/<env>_<n>/policy.pt``
(``evaluate.py --agent torch:PATH``, ``--agent pretrained:student``).
"""

from __future__ import annotations

from skygrip_agents.learning.student.agent import (
    REFLEX_TIME_TO_CONTACT,
    TRACK_CHECK_BEYOND,
    TRACK_CHECK_GAP,
    TRACK_CHECK_NEAR,
    TRACK_CHECK_RANGE,
    TRACK_CHECK_UNSEEN,
    StudentAgent,
    aim_target_short,
)
from skygrip_agents.learning.student.preprocess import DEPTH_SCALE, IMAGE_SIZE, aux_target, preprocess
from skygrip_agents.learning.student.reflexes import (
    BRAKE_STEPS,
    PLATE_DEPTH,
    REFLEX_CLIMB_RATE,
    REFLEX_STEPS,
    SCAN_YAW_RATE,
    brake_action,
    escape_action,
    plate_clearance,
    scan_action,
)
from skygrip_agents.learning.student.settings import (
    MAX_CLEARANCE_REFLEX,
    TRACK_GAIN,
    StudentSettings,
    StudentTraining,
)
from skygrip_agents.learning.student.training import VIEW_MARGIN, FrameBuffer, fit_round, in_view, train_student

__all__ = [
    "BRAKE_STEPS", "DEPTH_SCALE", "IMAGE_SIZE", "MAX_CLEARANCE_REFLEX", "PLATE_DEPTH", "REFLEX_CLIMB_RATE",
    "REFLEX_STEPS", "REFLEX_TIME_TO_CONTACT", "SCAN_YAW_RATE", "TRACK_CHECK_BEYOND", "TRACK_CHECK_GAP",
    "TRACK_CHECK_NEAR", "TRACK_CHECK_RANGE", "TRACK_CHECK_UNSEEN", "TRACK_GAIN", "VIEW_MARGIN", "FrameBuffer",
    "StudentAgent", "StudentSettings", "StudentTraining", "aim_target_short", "aux_target", "brake_action",
    "escape_action", "fit_round", "in_view", "plate_clearance", "preprocess", "scan_action", "train_student",
]
