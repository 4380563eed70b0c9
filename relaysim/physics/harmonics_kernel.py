"""One point's spherical-harmonic acceleration as a compiled loop (numba, ``fast`` extra).

The integrator evaluates the field one point at a time; :func:`acceleration_one` is the
recursion of :mod:`relaysim.physics.harmonics` (Cunningham's V, W to degree L + 1, then
Montenbruck & Gill eq. 3.33 term by term) as plain loops over numpy arrays, which numba
compiles (a few microseconds per call at degree 16, against about a millisecond for the
batched numpy path given one point). Without numba the field uses its numpy path.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .jit import compile_or_none


def acceleration_one(x, y, z, radius_m, mu_m3_s2, c, s):
    """Acceleration (ax, ay, az) [m/s^2] at (x, y, z) [m] of the unnormalised field c, s.

    Parameters
    ----------
    x, y, z : float
        Position [m], body frame.
    radius_m, mu_m3_s2 : float
        Reference radius [m] and GM [m^3/s^2].
    c, s : numpy.ndarray
        (L + 1, L + 1) unnormalised coefficients (C_nm = N_nm C̄_nm).

    Returns
    -------
    tuple of float
        (ax, ay, az) [m/s^2].
    """
    degree = c.shape[0] - 1
    top = degree + 1
    r2 = x * x + y * y + z * z
    rho = radius_m / r2
    xr, yr, zr, rr = x * rho, y * rho, z * rho, radius_m * rho
    v = np.zeros((top + 2, top + 2))
    w = np.zeros((top + 2, top + 2))
    v[0, 0] = radius_m / math.sqrt(r2)
    for m in range(top + 1):
        if m > 0:
            f = 2.0 * m - 1.0
            vp, wp = v[m - 1, m - 1], w[m - 1, m - 1]
            v[m, m] = f * (xr * vp - yr * wp)
            w[m, m] = f * (xr * wp + yr * vp)
        if m + 1 <= top:
            f = 2.0 * m + 1.0
            v[m + 1, m] = f * zr * v[m, m]
            w[m + 1, m] = f * zr * w[m, m]
        for n in range(m + 2, top + 1):
            a = (2.0 * n - 1.0) / (n - m)
            b = (n + m - 1.0) / (n - m)
            v[n, m] = a * zr * v[n - 1, m] - b * rr * v[n - 2, m]
            w[n, m] = a * zr * w[n - 1, m] - b * rr * w[n - 2, m]
    ax = 0.0
    ay = 0.0
    az = 0.0
    for n in range(degree + 1):
        c0 = c[n, 0]
        ax -= c0 * v[n + 1, 1]
        ay -= c0 * w[n + 1, 1]
        az -= (n + 1) * c0 * v[n + 1, 0]
        for m in range(1, n + 1):
            cm, sm = c[n, m], s[n, m]
            k = (n - m + 2.0) * (n - m + 1.0)
            vu, wu = v[n + 1, m + 1], w[n + 1, m + 1]
            vd, wd = v[n + 1, m - 1], w[n + 1, m - 1]
            ax += 0.5 * ((-cm * vu - sm * wu) + k * (cm * vd + sm * wd))
            ay += 0.5 * ((-cm * wu + sm * vu) + k * (-cm * wd + sm * vd))
            az += (n - m + 1.0) * (-cm * v[n + 1, m] - sm * w[n + 1, m])
    scale = mu_m3_s2 / (radius_m * radius_m)
    return scale * ax, scale * ay, scale * az


@functools.cache
def compiled():
    """:func:`acceleration_one` compiled by numba, or None without numba.

    Returns
    -------
    callable or None
        The compiled kernel (compiled or loaded from the cache at its first call).
    """
    return compile_or_none(acceleration_one, __file__)


def _points_loop(one):
    """The loop of :func:`compiled_points` around the compiled one-point kernel."""

    def points(r, radius_m, mu_m3_s2, c, s, out):
        for k in range(r.shape[0]):
            ax, ay, az = one(r[k, 0], r[k, 1], r[k, 2], radius_m, mu_m3_s2, c[k], s[k])
            out[k, 0] = ax
            out[k, 1] = ay
            out[k, 2] = az

    return points


@functools.cache
def compiled_points():
    """Many points, each with its own unnormalised coefficients, compiled (or None).

    ``points(r (K, 3), radius_m, mu_m3_s2, c (K, L+1, L+1), s (K, L+1, L+1), out (K, 3))``
    fills ``out`` with :func:`acceleration_one` at each point with its own c, s: a
    filter's sigma points, each with its own estimated coefficients, in one call. A
    closure around the compiled one-point kernel (numba compiles it per process, about
    a second; closures are not cached).

    Returns
    -------
    callable or None
        The compiled loop; None without numba.
    """
    one = compiled()
    if one is None:
        return None
    import numba

    return numba.njit(nogil=True)(_points_loop(one))


__all__ = ["acceleration_one", "compiled", "compiled_points"]
