"""The flower-head clearances of N envs in compiled code, bit for bit :mod:`skygrip_env.geometry`.

:func:`~skygrip_env.geometry.head_clearance` measures, per head, ``math.hypot`` of the
distance beside the head and the distance in front of (or behind) it. CPython computes
``math.hypot`` with its own correctly-rounded-in-practice algorithm (``vector_norm`` in
``Modules/mathmodule.c``: lossless scaling by a power of two, Dekker's exact squares,
compensated sums, one Newton correction), which neither the C library's ``hypot`` nor
numpy's reproduces bit for bit. :func:`hypot` here is that algorithm, operation for
operation (no ``fastmath``: no fused multiply-adds, no reordering). :data:`EXACT` records
whether it agrees with ``math.hypot`` on this interpreter (checked once at import on a
seeded sample that includes zeros, huge, tiny and subnormal values); where it does not (a
future CPython that changes the algorithm), :func:`head_clearances` falls back to the
Python function per env, so the batched env's values stay the single env's either way.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from skygrip_env import scene
from skygrip_env.geometry import _PLATE_CORNERS, head_clearance

__all__ = ["EXACT", "head_clearances", "heads_array", "hypot", "plate_clearances"]

_DBL_MIN = 2.2250738585072014e-308
_VELTKAMP = 134217729.0  # 2**27 + 1: splits a double into two 26-bit halves


@njit(cache=True, nogil=True)
def _square(x):  # pragma: no cover  (compiled)
    """x * x as an exact (hi, lo) pair (Dekker's product of x's Veltkamp halves)."""
    t = x * _VELTKAMP
    hi = t - (t - x)
    lo = x - hi
    p = hi * hi
    q = hi * lo + lo * hi
    z = p + q
    return z, p - z + q + lo * lo


@njit(cache=True, nogil=True)
def _product(x, y):  # pragma: no cover  (compiled)
    """x * y as an exact (hi, lo) pair."""
    t = x * _VELTKAMP
    xh = t - (t - x)
    xl = x - xh
    t = y * _VELTKAMP
    yh = t - (t - y)
    yl = y - yh
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@njit(cache=True, nogil=True)
def hypot(a, b):  # pragma: no cover  (compiled)
    """``math.hypot(a, b)`` by CPython's algorithm (see the module docstring)."""
    a, b = abs(a), abs(b)
    found_nan = a != a or b != b
    largest = 0.0
    if a > largest:
        largest = a
    if b > largest:
        largest = b
    if largest == math.inf:
        return largest
    if found_nan:
        return math.nan
    if largest == 0.0:
        return largest
    unit = 1.0
    _, exponent = math.frexp(largest)
    if exponent < -1023:  # subnormal: CPython rescales by DBL_MIN first
        a, b, largest, unit = a / _DBL_MIN, b / _DBL_MIN, largest / _DBL_MIN, _DBL_MIN
        _, exponent = math.frexp(largest)
    scale = math.ldexp(1.0, -exponent)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for x in (a * scale, b * scale):
        hi, lo = _square(x)
        total = csum + hi
        frac2 += (csum - total) + hi
        csum = total
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _product(-h, h)
    total = csum + hi
    frac2 += (csum - total) + hi
    csum = total
    frac1 += lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return unit * (h / scale)


@njit(cache=True, nogil=True)
def _head_clearance(x, y, z, heads, depth):  # pragma: no cover  (compiled)
    """:func:`skygrip_env.geometry.head_clearance` of point (x, y, z); ``heads`` (H, 7): front
    centre, normal, radius. Its comparisons in the same sense (Python's ``max``/``min`` keep
    the first of equals)."""
    best = math.inf
    for h in range(heads.shape[0]):
        rx, ry, rz = x - heads[h, 0], y - heads[h, 1], z - heads[h, 2]
        nx, ny, nz = heads[h, 3], heads[h, 4], heads[h, 5]
        axial = rx * nx + ry * ny + rz * nz
        lx, ly, lz = rx - axial * nx, ry - axial * ny, rz - axial * nz
        beside = math.sqrt(lx * lx + ly * ly + lz * lz) - heads[h, 6]
        outside = axial if axial > 0.0 else (-depth - axial if axial < -depth else 0.0)
        if beside <= 0.0 and outside == 0.0:
            clearance = axial
        else:
            clearance = hypot(0.0 if 0.0 > beside else beside, outside)
        if clearance < best:
            best = clearance
    return best


@njit(cache=True, nogil=True)
def _head_clearances(points, heads, active, depth, out):  # pragma: no cover  (compiled)
    for i in range(points.shape[0]):
        if active[i]:
            out[i] = _head_clearance(points[i, 0], points[i, 1], points[i, 2], heads[i], depth)


@njit(cache=True, nogil=True)
def _min_corner_clearances(corners, heads, active, depth, out):  # pragma: no cover  (compiled)
    for i in range(corners.shape[0]):
        if active[i]:
            best = _head_clearance(corners[i, 0, 0], corners[i, 0, 1], corners[i, 0, 2], heads[i], depth)
            for c in range(1, corners.shape[1]):
                value = _head_clearance(corners[i, c, 0], corners[i, c, 1], corners[i, c, 2], heads[i], depth)
                if value < best:
                    best = value
            out[i] = best


def _agrees_with_math_hypot() -> bool:
    rng = np.random.default_rng(20261221)
    values = np.concatenate([rng.uniform(-s, s, 400) for s in (1e-300, 1e-3, 0.3, 1.0, 7.0, 1e300)])
    values[::9] = 0.0
    values[1::37] = 5e-320  # subnormal
    pairs = zip(values.tolist(), rng.permutation(values).tolist(), strict=True)
    return all(hypot(a, b) == math.hypot(a, b) for a, b in pairs)


#: Whether :func:`hypot` matches this interpreter's ``math.hypot`` (else the Python fallback runs).
EXACT = _agrees_with_math_hypot()


def heads_array(heads) -> np.ndarray:
    """An env's ``_head_fronts`` (front, normal, radius per head) as an (H, 7) float64 array."""
    return np.array([(*front, *normal, radius) for front, normal, radius in heads], dtype=np.float64).reshape(-1, 7)


def head_clearances(points: np.ndarray, heads: np.ndarray, active: np.ndarray) -> np.ndarray:
    """:func:`~skygrip_env.geometry.head_clearance` of each active env's point ((N, 3)) to its
    heads ((N, H, 7), :func:`heads_array` rows); 0 for the inactive rows."""
    out = np.zeros(points.shape[0])
    if EXACT:
        _head_clearances(np.ascontiguousarray(points, dtype=np.float64), heads, active, scene.HEAD_DEPTH, out)
    else:
        for i in np.flatnonzero(active):
            out[i] = head_clearance(points[i], _rows(heads[i]))
    return out


def plate_clearances(ee: np.ndarray, ee_mat: np.ndarray, heads: np.ndarray, active: np.ndarray) -> np.ndarray:
    """:func:`~skygrip_env.geometry.plate_clearance` of each active env ((N, 3) sites, (N, 9)
    rotations): the corners by the same matrix product per env (numpy's ``matmul`` over the
    stack), then the nearest corner's clearance."""
    corners = ee[:, None, :] + np.matmul(_PLATE_CORNERS, ee_mat.reshape(-1, 3, 3).transpose(0, 2, 1))
    out = np.zeros(ee.shape[0])
    if EXACT:
        _min_corner_clearances(np.ascontiguousarray(corners), heads, active, scene.HEAD_DEPTH, out)
    else:
        for i in np.flatnonzero(active):
            out[i] = min(head_clearance(c, _rows(heads[i])) for c in corners[i])
    return out


def _rows(heads: np.ndarray) -> list:
    return [(tuple(h[0:3]), tuple(h[3:6]), h[6]) for h in heads.tolist()]
