"""Where fields of MuJoCo's ``mjData`` and ``mjContact`` sit in memory, for compiled code.

The batched physics (:mod:`skygrip_env.batch_physics`) reads, after each ``mj_step`` of
each env, the contact count and the contacts' geoms straight from ``mjData``. The offsets
come from the Python bindings' own introspection of the C headers
(``mujoco.introspect.structs``), laid out by :mod:`ctypes` with the platform's C rules, and
:func:`layout` checks them against the bindings before anything uses them: pointers
read at the computed offsets must be the bindings' arrays, and the contact count and geoms
read there must be the bindings' on a scene with contacts. A mismatch (another MuJoCo,
another ABI) raises :class:`LayoutError`; the batched physics then reads the contacts
through the bindings instead.
"""

from __future__ import annotations

import ctypes
import functools
import re
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["LayoutError", "MjLayout", "layout"]

_SCALARS = {"int": ctypes.c_int, "mjtNum": ctypes.c_double, "mjtBool": ctypes.c_ubyte, "mjtSize": ctypes.c_uint64,
            "size_t": ctypes.c_size_t, "uintptr_t": ctypes.c_size_t, "uint64_t": ctypes.c_uint64,
            "mjtByte": ctypes.c_ubyte, "float": ctypes.c_float, "char": ctypes.c_char}
_ARRAY = re.compile(r"^(.*?)\s*\[(\d+)\]$")


class LayoutError(RuntimeError):
    """The computed offsets do not match what the MuJoCo bindings read."""


@dataclass(frozen=True)
class MjLayout:
    """Byte offsets in ``mjData`` (``ncon``, the ``contact`` pointer) and in ``mjContact``
    (``geom1``, ``geom2``) and the size of one ``mjContact``."""

    ncon: int
    contact: int
    geom1: int
    geom2: int
    contact_size: int


def _ctype(name: str):
    name = name.strip()
    match = _ARRAY.match(name)
    if match:
        return _ctype(match.group(1)) * int(match.group(2))
    if name.endswith("*"):
        return ctypes.c_void_p
    if name in _SCALARS:
        return _SCALARS[name]
    return _struct(name)


@functools.cache
def _struct(name: str):
    from mujoco.introspect import structs  # the bindings' description of the C headers

    fields = [(f.name, _ctype(str(f.type))) for f in structs.STRUCTS[name].fields]
    return type(name, (ctypes.Structure,), {"_fields_": fields})


def _check(found, expected, what: str) -> None:
    if found != expected:
        raise LayoutError(f"mjData layout: {what} read {found!r} where the bindings give {expected!r}")


@functools.cache
def layout() -> MjLayout:
    """The checked offsets (computed once per process); :class:`LayoutError` if they do not hold."""
    data_t, contact_t = _struct("mjData"), _struct("mjContact")
    out = MjLayout(ncon=data_t.ncon.offset, contact=data_t.contact.offset, geom1=contact_t.geom1.offset,
                   geom2=contact_t.geom2.offset, contact_size=ctypes.sizeof(contact_t))
    # Three spheres resting on a plane: three contacts, with known geoms.
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><geom type='plane' size='1 1 .1'/>"
        + "".join(f"<body pos='{x} 0 .09'><freejoint/><geom size='.1'/></body>" for x in (-0.5, 0.0, 0.5))
        + "</worldbody></mujoco>")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    base = data._address
    _check(ctypes.c_void_p.from_address(base + data_t.qpos.offset).value, data.qpos.ctypes.data, "qpos")
    _check(ctypes.c_int.from_address(base + out.ncon).value, data.ncon, "ncon")
    if data.ncon == 0:
        raise LayoutError("mjData layout: the check scene has no contacts")
    contacts = ctypes.c_void_p.from_address(base + out.contact).value
    _check(contacts + out.geom1, data.contact.geom1.ctypes.data, "contact[0].geom1's address")
    _check(int(data.contact.geom1.strides[0]), out.contact_size, "sizeof(mjContact)")
    geoms = [(ctypes.c_int.from_address(contacts + c * out.contact_size + out.geom1).value,
              ctypes.c_int.from_address(contacts + c * out.contact_size + out.geom2).value) for c in range(data.ncon)]
    _check(geoms, [tuple(int(g) for g in pair) for pair in np.stack([data.contact.geom1, data.contact.geom2], 1)],
           "the contacts' geoms")
    return out
