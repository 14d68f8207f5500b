"""Why an episode ends: contacts (flower or room), leaving the room, flipping, diverged physics."""

from __future__ import annotations

import mujoco
import numpy as np

from skygrip_env.observation import ROOM_HALF, ROOM_HEIGHT

_DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                        mujoco.mjtWarning.mjWARN_BADQACC)
# Collision bits of the scene (skygrip_env.scene): robot 1, room 2, flower 4.
_ROBOT, _ROOM, _FLOWER = 1, 2, 4


class ContactClassifier:
    """Tells, from ``data.contact``, whether the robot touches a flower or the room."""

    def __init__(self, model: mujoco.MjModel) -> None:
        contype = model.geom_contype
        self._robot = contype == _ROBOT
        self._flower = contype == _FLOWER
        self._room = contype == _ROOM

    def __call__(self, data: mujoco.MjData) -> tuple[bool, bool]:
        """(flower contact, room contact) among the current contacts."""
        con = data.contact
        g1, g2 = con.geom1, con.geom2
        robot1, robot2 = self._robot[g1], self._robot[g2]
        flower = np.any((robot1 & self._flower[g2]) | (robot2 & self._flower[g1]))
        room = np.any((robot1 & self._room[g2]) | (robot2 & self._room[g1]))
        return bool(flower), bool(room)


def termination_reason(data: mujoco.MjData, body_id: int, flower_contact: bool,
                       room_contact: bool) -> str | None:
    """``"non_finite"``, ``"flower_contact"``, ``"crash"``, ``"out_of_room"`` or None (in that priority)."""
    d = data
    # MuJoCo resets the data itself when qpos/qvel/qacc go bad: its warnings tell.
    if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))) or \
            any(d.warning[w].number > 0 for w in _DIVERGENCE_WARNINGS):
        return "non_finite"
    if flower_contact:
        return "flower_contact"
    if room_contact:
        return "crash"
    x, y, z = d.qpos[0:3]
    if abs(x) > ROOM_HALF or abs(y) > ROOM_HALF or z > ROOM_HEIGHT or z < 0.0:
        return "out_of_room"
    if d.xmat[body_id][8] < 0.0:  # body z points down: flipped
        return "crash"
    return None


def recover_from_divergence(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Keep observations finite after the physics diverged (the episode is ending)."""
    d = data
    d.qpos[:] = np.nan_to_num(d.qpos, nan=0.0, posinf=0.0, neginf=0.0)
    d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0) if not np.any(d.qpos[3:7]) else d.qpos[3:7]
    d.qvel[:] = 0.0
    d.act[:] = 0.0
    mujoco.mj_forward(model, d)
