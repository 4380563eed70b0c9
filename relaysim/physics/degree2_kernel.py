"""Compiled right-hand sides for the filters in a degree-2 field (numba, the ``fast`` extra).

A filter's propagation calls its right-hand side tens of thousands of times a day on a
handful of states: a UKF's 2L + 1 sigma points stacked in one ODE, or an EKF's state with
its 6 x 6 state-transition matrix. In numpy most of each call is the cost of the call
itself. These kernels are the same equations as
:class:`~relaysim.physics.gravity.C20C22` (the point mass is C20 = C22 = 0) with the
rotating frame's Coriolis and centrifugal terms, term for term, in compiled loops:

- :func:`derivative_points`: y' of K stacked states (K * 6 flat);
- :func:`stm_derivative`: the state with its variational equations, z = [y, vec Phi]
  (6 + 36), Phi' = A Phi with A = [[0, I], [G + w^2 diag(1, 1, 0), -2 [w x]]];
- :func:`integrate`: DOP853 over a filter's leg on either, without scipy's per-call
  cost.

:func:`compiled` returns them compiled, or None without numba (the callers keep their
numpy paths; the results agree to rounding, tests/test_degree2_kernel.py).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import compile_or_none


def _acc_grad(x, y, z, mu, k20, k22, want_grad, g):
    """The degree-2 acceleration (and, if ``want_grad``, its gradient into g (3, 3))."""
    r2 = x * x + y * y + z * z
    rn = math.sqrt(r2)
    ir2 = 1.0 / r2
    ir3 = ir2 / rn
    ir5 = ir3 * ir2
    ir7 = ir5 * ir2
    p20 = 3.0 * z * z - r2
    p22 = x * x - y * y
    common = -mu * ir3 - 5.0 * (k20 * p20 + k22 * p22) * ir7
    qx = -2.0 * k20 + 2.0 * k22
    qy = -2.0 * k20 - 2.0 * k22
    qz = 4.0 * k20
    ax = x * common + x * qx * ir5
    ay = y * common + y * qy * ir5
    az = z * common + z * qz * ir5
    if want_grad:
        # the quadratic form of the gradient path (gravity.C20C22.gradient_xyz)
        q0 = 0.5 * qx
        q1 = 0.5 * qy
        q2 = 0.5 * qz
        ir9 = ir7 * ir2
        p = q0 * x * x + q1 * y * y + q2 * z * z
        r = (x, y, z)
        q = (q0, q1, q2)
        for i in range(3):
            for j in range(3):
                rij = r[i] * r[j]
                v = 3.0 * mu * rij * ir5 - 10.0 * (q[i] + q[j]) * rij * ir7 + 35.0 * p * rij * ir9
                if i == j:
                    v += -mu * ir3 + 2.0 * q[i] * ir5 - 5.0 * p * ir7
                g[i, j] = v
    return ax, ay, az


def derivative_points(zf, mu, k20, k22, w):
    """y' of K states stacked flat (K * 6), in the frame spinning at w about +z.

    Parameters
    ----------
    zf : ndarray (K * 6,)
        States (position [m], velocity [m/s]) one after another.
    mu : float
        GM [m^3/s^2].
    k20, k22 : float
        mu C20 R^2 / 2 and 3 mu C22 R^2 [m^5/s^2].
    w : float
        The frame's spin rate [rad/s] (0: no frame terms).

    Returns
    -------
    ndarray (K * 6,)
        (v, v') per state.
    """
    out = np.empty_like(zf)
    g = np.empty((3, 3))
    for k in range(zf.shape[0] // 6):
        b = 6 * k
        x, y, z = zf[b], zf[b + 1], zf[b + 2]
        vx, vy, vz = zf[b + 3], zf[b + 4], zf[b + 5]
        ax, ay, az = _acc(x, y, z, mu, k20, k22, False, g)
        out[b], out[b + 1], out[b + 2] = vx, vy, vz
        out[b + 3] = ax + 2.0 * w * vy + w * w * x
        out[b + 4] = ay - 2.0 * w * vx + w * w * y
        out[b + 5] = az
    return out


def stm_derivative(zf, mu, k20, k22, w):
    """[y', vec(A Phi)] of one state with its 6 x 6 Phi (z = [y, Phi row-major], 42).

    Parameters
    ----------
    zf : ndarray (42,)
        The state (6) and Phi row by row (36).
    mu : float
        GM [m^3/s^2].
    k20, k22 : float
        mu C20 R^2 / 2 and 3 mu C22 R^2 [m^5/s^2].
    w : float
        The frame's spin rate [rad/s].

    Returns
    -------
    ndarray (42,)
        The derivative.
    """
    out = np.empty_like(zf)
    g = np.empty((3, 3))
    x, y, z = zf[0], zf[1], zf[2]
    vx, vy, vz = zf[3], zf[4], zf[5]
    ax, ay, az = _acc(x, y, z, mu, k20, k22, True, g)
    out[0], out[1], out[2] = vx, vy, vz
    out[3] = ax + 2.0 * w * vy + w * w * x
    out[4] = ay - 2.0 * w * vx + w * w * y
    out[5] = az
    g[0, 0] += w * w
    g[1, 1] += w * w
    for c in range(6):
        # rows 0-2 of A Phi: Phi's rows 3-5
        for i in range(3):
            out[6 + 6 * i + c] = zf[6 + 6 * (3 + i) + c]
        p0, p1, p2 = zf[6 + c], zf[12 + c], zf[18 + c]
        p3, p4 = zf[24 + c], zf[30 + c]
        out[24 + c] = g[0, 0] * p0 + g[0, 1] * p1 + g[0, 2] * p2 + 2.0 * w * p4
        out[30 + c] = g[1, 0] * p0 + g[1, 1] * p1 + g[1, 2] * p2 - 2.0 * w * p3
        out[36 + c] = g[2, 0] * p0 + g[2, 1] * p1 + g[2, 2] * p2
    return out


def integrate(kind, z0, t0, t1, rtol, atol, h0, mu, k20, k22, w, a, b, c, e3, e5):
    """DOP853 from t0 to t1 on one of the kernels, with scipy's step control, compiled.

    scipy's ``solve_ivp(method="DOP853")`` costs about a millisecond a call before its
    first step, most of a filter's 60-s leg. This is the same method (Hairer's
    coefficients as scipy holds them, its error norm and step-size rule, the first step
    given), so that it takes the same steps to rounding (tests/test_degree2_kernel.py).

    Parameters
    ----------
    kind : int
        0: :func:`derivative_points`; 1: :func:`stm_derivative`.
    z0 : ndarray (m,)
        The start.
    t0, t1 : float
        Start and end [s] (t1 > t0).
    rtol : float
        Relative tolerance.
    atol : ndarray (m,)
        Absolute tolerances.
    h0 : float
        The first step [s], > 0.
    mu, k20, k22, w : float
        The field's constants and the frame's spin (as the kernels).
    a, b, c, e3, e5 : ndarray
        DOP853's tableau (12 x 12, 12, 12) and error weights (13, 13).

    Returns
    -------
    z1 : ndarray (m,)
        The state at t1 (at the last time reached if the step became too small).
    nfev : int
        Right-hand-side evaluations.
    status : int
        0 when t1 was reached, -1 when the step fell below ten spacings of t.
    """
    m = z0.shape[0]
    k = np.empty((13, m))
    y = z0.copy()
    t = t0
    h_abs = abs(h0)
    f = _deriv(y, mu, k20, k22, w) if kind == 0 else _stm(y, mu, k20, k22, w)
    nfev = 1
    exponent = -1.0 / 8.0
    while t < t1:
        min_step = 10.0 * abs(t) * 2.220446049250313e-16 + 1e-300
        accepted = False
        rejected = False
        while not accepted:
            if h_abs < min_step:
                return y, nfev, -1
            t_new = t + h_abs
            if t_new > t1:
                t_new = t1
            h = t_new - t
            h_abs = abs(h)
            k[0] = f
            for st in range(1, 12):
                yi = y.copy()
                for i in range(m):
                    acc = 0.0
                    for j in range(st):
                        acc += k[j, i] * a[st, j]
                    yi[i] += acc * h
                k[st] = _deriv(yi, mu, k20, k22, w) if kind == 0 else _stm(yi, mu, k20, k22, w)
            y_new = y.copy()
            for i in range(m):
                acc = 0.0
                for j in range(12):
                    acc += k[j, i] * b[j]
                y_new[i] += h * acc
            f_new = _deriv(y_new, mu, k20, k22, w) if kind == 0 else _stm(y_new, mu, k20, k22, w)
            k[12] = f_new
            nfev += 12
            n5 = 0.0
            n3 = 0.0
            for i in range(m):
                sc = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
                s5 = 0.0
                s3 = 0.0
                for j in range(13):
                    s5 += k[j, i] * e5[j]
                    s3 += k[j, i] * e3[j]
                n5 += (s5 / sc) ** 2
                n3 += (s3 / sc) ** 2
            if n5 == 0.0 and n3 == 0.0:
                err = 0.0
            else:
                err = h_abs * n5 / math.sqrt((n5 + 0.01 * n3) * m)
            if err < 1.0:
                factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err**exponent)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(0.2, 0.9 * err**exponent)
                rejected = True
        t = t_new
        y = y_new
        f = f_new
    return y, nfev, 0


_acc = _acc_grad
_deriv = derivative_points
_stm = stm_derivative
_COMPILED: list = []


def compiled():
    """The kernels compiled by numba (cached), or None without numba.

    Returns
    -------
    tuple of callable or None
        (derivative_points, stm_derivative, integrate), compiled at their first call.
    """
    global _acc, _deriv, _stm
    if not _COMPILED:
        acc = compile_or_none(_acc_grad, __file__)
        if acc is None:
            _COMPILED.append(None)
        else:  # each kernel calls the compiled ones it needs (bound at its compilation)
            _acc = acc
            _deriv = compile_or_none(derivative_points, __file__)
            _stm = compile_or_none(stm_derivative, __file__)
            _COMPILED.append((_deriv, _stm, compile_or_none(integrate, __file__)))
    return _COMPILED[0]


def tableau():
    """DOP853's coefficients as scipy holds them: (a 12 x 12, b 12, c 12, e3 13, e5 13).

    Returns
    -------
    tuple of ndarray
        The arrays, contiguous float64.
    """
    from scipy.integrate._ivp import dop853_coefficients as co

    n = co.N_STAGES
    return tuple(
        np.ascontiguousarray(x, dtype=float) for x in (co.A[:n, :n], co.B, co.C[:n], co.E3, co.E5)
    )


__all__ = ["compiled", "derivative_points", "integrate", "stm_derivative", "tableau"]
