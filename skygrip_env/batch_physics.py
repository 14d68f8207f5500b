"""The physics of N envs in one compiled loop: the rate loop, the mixer and MuJoCo's ``mj_step``.

One agent step of an env is ``n_substeps`` physics steps, and the rate loop closes on
every one of them (:class:`~skygrip_env.actuation.FlightStack`), so the controls of a whole
step cannot be handed to MuJoCo's open-loop rollout. :class:`BatchPhysics` runs an agent
step of every env in one numba kernel (:mod:`skygrip_env.batch_kernels`): per env the drag
force, then per substep the body-rate PID and mixer of
:class:`~skygrip_env.flight_control.RateController` (the same arithmetic, term for term, so
the results are bit for bit the single env's), MuJoCo's own ``mj_step`` on the env's
``mjModel`` / ``mjData`` (its C symbol: the function the Python binding calls) and the
contacts read from ``mjData`` and classified as the single env does. The kernel releases
the GIL and may spread the envs over threads (MuJoCo steps separate ``mjData``
independently): one parallel region per agent step. The rotors' first-order lag is
MuJoCo's actuator dynamics.

In ``action_mode="velocity"`` the velocity cascade runs in Python per env between substeps
(it uses :func:`math.hypot` on quaternion terms the rate kernel does not carry), with one
kernel per substep; so does every mode where the ``mjData`` layout check of
:mod:`skygrip_env.mj_layout` fails (the contacts then read through the bindings).
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np

from skygrip_env import mj_layout
from skygrip_env import robot_spec as spec
from skygrip_env.batch_kernels import control_step, control_step_threads, kinematics, set_ctrl, substep, substep_threads
from skygrip_env.flight_control import RATE_INTEGRAL_LIMIT, RATE_KI, RATE_KP

__all__ = ["BatchPhysics"]


#: The warnings that mean the physics diverged (skygrip_env.termination), in this order.
DIVERGENCE = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
              mujoco.mjtWarning.mjWARN_BADQACC)


class BatchPhysics:
    """The flight stacks and physics of ``envs`` (SkyGrip envs of one id), stepped together.

    Args:
        envs: the unwrapped envs, each with its own ``model`` / ``data``.
        threads: numba threads the kernels spread the envs over (1: the calling thread only).

    After :meth:`step` the batch's state is in ``qpos``, ``qvel``, ``ee`` (the end-effector
    site), ``ee_mat`` (its rotation, row-major 3 x 3), ``body_mat`` (the airframe's) and
    ``warnings`` (the :data:`DIVERGENCE` counts), one row per env (rows of inactive envs keep
    their last values).
    """

    def __init__(self, envs: list, threads: int = 1) -> None:
        self.envs = list(envs)
        first = self.envs[0]
        self.action_mode = first.action_mode
        self.n_substeps = first.n_substeps
        self.threads = int(threads)
        n = len(self.envs)
        self._datas = [e.data for e in self.envs]
        self._classifiers = [e._contacts for e in self.envs]

        def addresses(get) -> np.ndarray:
            return np.array([get(e) for e in self.envs], dtype=np.uint64)

        self._model = addresses(lambda e: e.model._address)
        self._data = addresses(lambda e: e.data._address)
        self._qpos_at = addresses(lambda e: e.data.qpos.ctypes.data)
        self._qvel_at = addresses(lambda e: e.data.qvel.ctypes.data)
        self._ctrl_at = addresses(lambda e: e.data.ctrl.ctypes.data)
        self._site_xpos_at = addresses(lambda e: e.data.site_xpos.ctypes.data)
        self._site_xmat_at = addresses(lambda e: e.data.site_xmat.ctypes.data)
        self._xmat_at = addresses(lambda e: e.data.xmat.ctypes.data)
        self._warning_at = addresses(lambda e: e.data.warning.number.ctypes.data)
        stride = first.data.warning.number.strides[0] // 4  # int32 per mjWarningStat
        self._warning_index = np.array([int(w) * stride for w in DIVERGENCE], dtype=np.int64)
        self.nq, self.nv, self.nu = first.model.nq, first.model.nv, first.model.nu
        self.ee_site, self.body = int(first._ee_site), int(first._body_id)
        flights = [e._flight for e in self.envs]
        if any(list(f.rotor_ids) != [0, 1, 2, 3] for f in flights):
            raise ValueError("BatchPhysics expects the rotors as actuators 0-3 (the rate loop writes ctrl[0:4])")
        self._servo_ids = np.array(flights[0].servo_ids, dtype=np.int64)
        self._rotor_ids = np.arange(4, dtype=np.int64)
        self._inertia = np.array([f.rate_ctrl._inertia for f in flights], dtype=np.float64)
        self._alloc = np.array(flights[0].rate_ctrl._alloc_rows, dtype=np.float64)
        self._com_x = np.array([f._com_x for f in flights], dtype=np.float64)
        self._dt = float(first.physics_dt)
        self._kp, self._ki = np.array(RATE_KP, dtype=np.float64), np.array(RATE_KI, dtype=np.float64)
        self._integ = np.zeros((n, 3))
        self._ff = np.zeros((n, 2))
        self._thrust = np.zeros(n)
        self._rate_sp = np.zeros((n, 3))
        self.qpos, self.qvel = np.zeros((n, self.nq)), np.zeros((n, self.nv))
        self.ee, self.ee_mat, self.body_mat = np.zeros((n, 3)), np.zeros((n, 9)), np.zeros((n, 9))
        self.warnings = np.zeros((n, len(DIVERGENCE)), dtype=np.int32)
        self._xfrc_at = addresses(lambda e: e.data.xfrc_applied.ctypes.data)
        self._fused = self._contact_layout(first)
        #: Set to an (N, n_substeps, nu) float64 array, each step writes there the controls every
        #: ``mj_step`` got (the benchmark's floor replays them); None records nothing.
        self.record: np.ndarray | None = None
        self._no_record = np.zeros((0, 0, 0))

    def _contact_layout(self, first) -> bool:
        """Whether the whole agent step runs in one kernel (contacts read in compiled code): the
        mjData layout checks out and every env has the first's geoms. Sets the kernel's tables."""
        try:
            offsets = mj_layout.layout()
        except mj_layout.LayoutError:
            return False
        tables = [(c._robot, c._flower, c._room) for c in self._classifiers]
        if any(not all(np.array_equal(a, b) for a, b in zip(t, tables[0], strict=True)) for t in tables[1:]):
            return False
        self._robot, self._flower_geom, self._room_geom = (np.ascontiguousarray(t, dtype=np.bool_) for t in tables[0])
        self._offsets = tuple(np.uint64(v) for v in (offsets.ncon, offsets.contact, offsets.geom1, offsets.geom2,
                                                     offsets.contact_size))
        return True

    def refresh(self, i: int) -> None:
        """Read env ``i``'s state again from its ``mjData`` (after code outside the batch wrote
        to it, e.g. a test placing the vehicle); the next step starts from there."""
        e, d = self.envs[i], self._datas[i]
        mujoco.mj_kinematics(e.model, d)
        self.qpos[i], self.qvel[i] = d.qpos, d.qvel
        self.ee[i], self.ee_mat[i], self.body_mat[i] = d.site_xpos[self.ee_site], d.site_xmat[self.ee_site], \
            d.xmat[self.body]

    def reset_env(self, i: int) -> None:
        """Env ``i`` was reset: its rate loop's integrator starts empty (as ``RateController.reset``)."""
        self._integ[i] = 0.0
        self._ff[i] = 0.0

    def step(self, applied: np.ndarray, active: np.ndarray,
             force: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One agent step of every ``active`` env under its ``applied`` action ((N, 6), float64, in
        [-1, 1]): ``n_substeps`` of the mode's inner loop and ``mj_step``, then ``mj_kinematics``
        and the gathered state. ``force`` ((N, 3)): the drag force each env's airframe gets this
        step (None: the envs' ``xfrc_applied`` already hold it). Returns (flower contact, room
        contact) seen at any substep, (N,) each."""
        if self.threads > 1 and numba.get_num_threads() != self.threads:
            numba.set_num_threads(self.threads)
        n = len(self.envs)
        flower, room = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        active = np.ascontiguousarray(active, dtype=np.bool_)
        record = self._no_record if self.record is None else self.record
        set_ctrl(self._ctrl_at, active, self._servo_ids, applied[:, 4:6] * spec.JOINT_RANGE[1], self.nu)
        mode = self.action_mode
        pid = mode != "motors"
        if mode == "rates":
            # As FlightStack._inner_loop: the setpoints, and the trim for the thrust's moment about the CoM.
            self._thrust[:] = spec.MAX_COLLECTIVE_THRUST * 0.5 * (applied[:, 0] + 1.0)
            self._rate_sp[:] = applied[:, 1:4] * spec.MAX_BODY_RATES
            self._ff[:, 0] = 0.0
            self._ff[:, 1] = -self._thrust * self._com_x
        elif mode == "velocity":
            velocity = applied[:, 0:3] * spec.MAX_VELOCITY
            yaw_rate = applied[:, 3] * spec.MAX_YAW_RATE
            self._ff[:, 0] = 0.0
            self._ff[:, 1] = -spec.HOVER_THRUST * self._com_x
        else:
            set_ctrl(self._ctrl_at, active, self._rotor_ids,
                      spec.ROTOR_MAX_THRUST * 0.5 * (applied[:, 0:4] + 1.0), self.nu)
        if force is not None and self._fused and mode != "velocity":
            kernel = control_step if self.threads == 1 else control_step_threads
            kernel(self._model, self._data, self._qvel_at, self._ctrl_at, self._xfrc_at,
                   np.ascontiguousarray(force, dtype=np.float64), self.body, self.n_substeps, active, pid,
                   self._thrust, self._rate_sp, self._integ, self._ff, self._inertia, self._alloc, self._dt, self._kp,
                   self._ki, RATE_INTEGRAL_LIMIT, spec.ROTOR_MAX_THRUST, *self._offsets, self._robot,
                   self._flower_geom, self._room_geom, flower, room, record)
        else:
            self._step_each_substep(active, pid, force, record, flower, room,
                                   (velocity, yaw_rate) if mode == "velocity" else None)
        kinematics(self._model, self._data, active, self._qpos_at, self._qvel_at, self._site_xpos_at,
                    self._site_xmat_at, self._xmat_at, self._warning_at, self._warning_index, self.nq, self.nv,
                    self.ee_site, self.body, self.qpos, self.qvel, self.ee, self.ee_mat, self.body_mat,
                    self.warnings)
        return flower, room

    def _step_each_substep(self, active, pid, force, record, flower, room, velocity) -> None:
        """The substeps with Python between them: the velocity cascade per env (``velocity``: the
        setpoints), the contacts through the bindings (where the fused kernel does not apply)."""
        live = [(i, self._datas[i], self._classifiers[i]) for i in np.flatnonzero(active).tolist()]
        if force is not None:
            for i, d, _ in live:
                d.xfrc_applied[self.body, 0:3] = force[i]
        kernel = substep if self.threads == 1 else substep_threads
        for k in range(self.n_substeps):
            if velocity is not None:  # the cascade in Python (math.hypot), the rate loop compiled
                setpoints, yaw_rate = velocity
                for i, d, _ in live:
                    thrust, rates = self.envs[i]._flight.vel_ctrl.command(
                        setpoints[i].tolist(), float(yaw_rate[i]), d.qvel[0:3].tolist(), d.qpos[3:7].tolist())
                    self._thrust[i] = thrust
                    self._rate_sp[i] = rates
            kernel(self._model, self._data, self._qvel_at, self._ctrl_at, active, pid, self._thrust, self._rate_sp,
                   self._integ, self._ff, self._inertia, self._alloc, self._dt, self._kp, self._ki,
                   RATE_INTEGRAL_LIMIT, spec.ROTOR_MAX_THRUST, record, k)
            for i, d, contacts in live:
                if d.ncon:
                    f, r = contacts(d)
                    flower[i] |= f
                    room[i] |= r
