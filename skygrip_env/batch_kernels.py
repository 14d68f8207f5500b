"""The compiled kernels of the batched physics (:mod:`skygrip_env.batch_physics`).

numba functions that call MuJoCo's C ``mj_step`` and ``mj_kinematics`` on each env's
``mjModel`` / ``mjData`` (the addresses the Python bindings hold; libmujoco's symbols made
known to numba's linker at import), with the rate loop and mixer of
:class:`~skygrip_env.flight_control.RateController` term for term before each step, and,
in :func:`control_step`, the whole agent step of an env: the drag force, the substeps and
the contacts read straight from ``mjData`` (offsets from :mod:`skygrip_env.mj_layout`).
No ``fastmath``: no fused or reordered floating point, so the values are the single env's.
"""

from __future__ import annotations

import glob
import os

import llvmlite.binding as llvm
import mujoco
import numba
from numba import njit, prange, types
from numba.core.extending import intrinsic

__all__ = ["control_step", "control_step_threads", "kinematics", "set_ctrl", "substep", "substep_threads"]


def _load_mujoco() -> None:
    """Make libmujoco's symbols known to numba's JIT linker (mj_step, mj_kinematics)."""
    paths = glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")) or \
        glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*"))
    if not paths:
        raise ImportError(f"no libmujoco shared library beside {mujoco.__file__}")
    llvm.load_library_permanently(paths[0])


_load_mujoco()
_mj_step = types.ExternalFunction("mj_step", types.void(types.uint64, types.uint64))
_mj_kinematics = types.ExternalFunction("mj_kinematics", types.void(types.uint64, types.uint64))


@intrinsic
def _f64(typingctx, address):
    """A ``double*`` from an integer address (a numpy array's ``ctypes.data``)."""
    sig = types.CPointer(types.float64)(types.uint64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))
    return sig, codegen


@intrinsic
def _i32(typingctx, address):
    """An ``int*`` from an integer address."""
    sig = types.CPointer(types.int32)(types.uint64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int32)))
    return sig, codegen


@njit(cache=True, nogil=True)
def _env_substep(i, model, data, qvel, ctrl, pid, thrust, rate_sp, integ, ff, inertia, alloc, dt, kp, ki, lim,
                 fmax, record, k):  # pragma: no cover  (compiled)
    """One physics step of env ``i``: the rate loop's rotor thrusts (``pid``) into ``ctrl[0:4]``,
    then ``mj_step``. Term for term :meth:`RateController.rotor_thrusts`. With a non-empty
    ``record`` (N, n_substeps, nu), the controls ``mj_step`` gets go to ``record[i, k]``."""
    if pid:
        q = numba.carray(_f64(qvel[i]), (6,))
        out = numba.carray(_f64(ctrl[i]), (4,))
        ex = rate_sp[i, 0] - q[3]
        ey = rate_sp[i, 1] - q[4]
        ez = rate_sp[i, 2] - q[5]
        ix = integ[i, 0] + ex * dt
        if ix < -lim:
            ix = -lim
        if ix > lim:
            ix = lim
        iy = integ[i, 1] + ey * dt
        if iy < -lim:
            iy = -lim
        if iy > lim:
            iy = lim
        iz = integ[i, 2] + ez * dt
        if iz < -lim:
            iz = -lim
        if iz > lim:
            iz = lim
        integ[i, 0] = ix
        integ[i, 1] = iy
        integ[i, 2] = iz
        tx = inertia[i, 0] * (kp[0] * ex + ki[0] * ix) + ff[i, 0]
        ty = inertia[i, 1] * (kp[1] * ey + ki[1] * iy) + ff[i, 1]
        tz = inertia[i, 2] * (kp[2] * ez + ki[2] * iz)
        t = thrust[i]
        for r in range(4):
            f = alloc[r, 0] * t + alloc[r, 1] * tx + alloc[r, 2] * ty + alloc[r, 3] * tz
            out[r] = 0.0 if f < 0.0 else (fmax if f > fmax else f)
    if record.shape[0] > 0:
        c = numba.carray(_f64(ctrl[i]), (record.shape[2],))
        for j in range(record.shape[2]):
            record[i, k, j] = c[j]
    _mj_step(model[i], data[i])


@njit(cache=True, nogil=True)
def substep(model, data, qvel, ctrl, active, pid, thrust, rate_sp, integ, ff, inertia, alloc, dt, kp, ki, lim,
             fmax, record, k):  # pragma: no cover  (compiled)
    """:func:`_env_substep` of every active env, one after another (one thread)."""
    for i in range(model.shape[0]):
        if active[i]:
            _env_substep(i, model, data, qvel, ctrl, pid, thrust, rate_sp, integ, ff, inertia, alloc, dt, kp, ki,
                         lim, fmax, record, k)


@njit(cache=True, nogil=True, parallel=True)
def substep_threads(model, data, qvel, ctrl, active, pid, thrust, rate_sp, integ, ff, inertia, alloc, dt, kp,
                     ki, lim, fmax, record, k):  # pragma: no cover  (compiled)
    """:func:`_env_substep` of every active env, the envs spread over numba's threads."""
    for i in prange(model.shape[0]):
        if active[i]:
            _env_substep(i, model, data, qvel, ctrl, pid, thrust, rate_sp, integ, ff, inertia, alloc, dt, kp, ki,
                         lim, fmax, record, k)


@intrinsic
def _u64(typingctx, address):
    """A ``uint64*`` (a pointer read as an integer) from an integer address."""
    sig = types.CPointer(types.uint64)(types.uint64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.uint64)))
    return sig, codegen


@njit(cache=True, nogil=True)
def _env_control_step(i, model, data, qvel, ctrl, xfrc, force, body, n_substeps, pid, thrust, rate_sp, integ, ff,
                      inertia, alloc, dt, kp, ki, lim, fmax, ncon_at, contact_at, geom1_at, geom2_at,
                      contact_size, robot, flower_geom, room_geom, flower, room,
                      record):  # pragma: no cover  (compiled)
    """A whole agent step of env ``i``: the drag force into ``xfrc_applied``, then ``n_substeps`` of
    (rate loop, ``mj_step``, contacts read from ``mjData`` and classified as the single env's
    :class:`~skygrip_env.termination.ContactClassifier` does)."""
    f = numba.carray(_f64(xfrc[i]), (6 * (body + 1),))
    for k in range(3):
        f[6 * body + k] = force[i, k]
    for k in range(n_substeps):
        _env_substep(i, model, data, qvel, ctrl, pid, thrust, rate_sp, integ, ff, inertia, alloc, dt, kp, ki, lim,
                     fmax, record, k)
        ncon = _i32(data[i] + ncon_at)[0]
        if ncon > 0:
            base = _u64(data[i] + contact_at)[0]
            for c in range(ncon):
                at = base + numba.uint64(c) * contact_size  # unsigned throughout: no float promotion
                g1 = _i32(at + geom1_at)[0]
                g2 = _i32(at + geom2_at)[0]
                if (robot[g1] and flower_geom[g2]) or (robot[g2] and flower_geom[g1]):
                    flower[i] = True
                if (robot[g1] and room_geom[g2]) or (robot[g2] and room_geom[g1]):
                    room[i] = True


@njit(cache=True, nogil=True)
def control_step(model, data, qvel, ctrl, xfrc, force, body, n_substeps, active, pid, thrust, rate_sp, integ,
                  ff, inertia, alloc, dt, kp, ki, lim, fmax, ncon_at, contact_at, geom1_at, geom2_at, contact_size,
                  robot, flower_geom, room_geom, flower, room, record):  # pragma: no cover  (compiled)
    """:func:`_env_control_step` of every active env, one after another (one thread)."""
    for i in range(model.shape[0]):
        if active[i]:
            _env_control_step(i, model, data, qvel, ctrl, xfrc, force, body, n_substeps, pid, thrust, rate_sp, integ,
                              ff, inertia, alloc, dt, kp, ki, lim, fmax, ncon_at, contact_at, geom1_at, geom2_at,
                              contact_size, robot, flower_geom, room_geom, flower, room, record)


@njit(cache=True, nogil=True, parallel=True)
def control_step_threads(model, data, qvel, ctrl, xfrc, force, body, n_substeps, active, pid, thrust, rate_sp,
                          integ, ff, inertia, alloc, dt, kp, ki, lim, fmax, ncon_at, contact_at, geom1_at, geom2_at,
                          contact_size, robot, flower_geom, room_geom, flower, room,
                          record):  # pragma: no cover  (compiled)
    """:func:`_env_control_step` of every active env, the envs spread over numba's threads (one
    parallel region per agent step)."""
    for i in prange(model.shape[0]):
        if active[i]:
            _env_control_step(i, model, data, qvel, ctrl, xfrc, force, body, n_substeps, pid, thrust, rate_sp, integ,
                              ff, inertia, alloc, dt, kp, ki, lim, fmax, ncon_at, contact_at, geom1_at, geom2_at,
                              contact_size, robot, flower_geom, room_geom, flower, room, record)


@njit(cache=True, nogil=True)
def kinematics(model, data, active, qpos, qvel, site_xpos, site_xmat, xmat, warning, warning_index, nq, nv,
                site, body, out_qpos, out_qvel, out_ee, out_ee_mat, out_body_mat,
                out_warning):  # pragma: no cover  (compiled)
    """``mj_kinematics`` of every active env, then its state into the batch's arrays: qpos, qvel,
    the end-effector site's position and rotation, the body's rotation, and the counts of the
    warnings at ``warning_index`` (int32 offsets into ``mjData.warning``)."""
    for i in range(model.shape[0]):
        if not active[i]:
            continue
        _mj_kinematics(model[i], data[i])
        p = numba.carray(_f64(qpos[i]), (nq,))
        v = numba.carray(_f64(qvel[i]), (nv,))
        for k in range(nq):
            out_qpos[i, k] = p[k]
        for k in range(nv):
            out_qvel[i, k] = v[k]
        sx = numba.carray(_f64(site_xpos[i]), (3 * (site + 1),))
        sm = numba.carray(_f64(site_xmat[i]), (9 * (site + 1),))
        bm = numba.carray(_f64(xmat[i]), (9 * (body + 1),))
        for k in range(3):
            out_ee[i, k] = sx[3 * site + k]
        for k in range(9):
            out_ee_mat[i, k] = sm[9 * site + k]
            out_body_mat[i, k] = bm[9 * body + k]
        w = numba.carray(_i32(warning[i]), (warning_index.max() + 1,))
        for k in range(warning_index.shape[0]):
            out_warning[i, k] = w[warning_index[k]]


@njit(cache=True, nogil=True)
def set_ctrl(ctrl, active, columns, values, nu):  # pragma: no cover  (compiled)
    """``ctrl[i][columns] = values[i]`` for every active env."""
    for i in range(ctrl.shape[0]):
        if not active[i]:
            continue
        c = numba.carray(_f64(ctrl[i]), (nu,))
        for k in range(columns.shape[0]):
            c[columns[k]] = values[i, k]
