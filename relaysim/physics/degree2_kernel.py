"""Compiled integrators for a lone degree-2 field (numba, the ``fast`` extra).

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
  cost;
- :func:`trajectory`: a whole orbit by scipy's dop853 (``propagation.method = "dop853"``)
  step for step, every node kept, for ``propagate`` (30x faster: no Python call per
  stage; the same nodes bit for bit, tests/test_propagate_compiled.py).

:func:`compiled` returns them compiled, or None without numba (the callers keep their
numpy paths; the results agree to rounding, tests/test_degree2_kernel.py).
"""

from __future__ import annotations

import functools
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


def _rhs_into(y, out, mu, k20, k22, w, g):
    """y' of one state (6,) into out (6,), as ``Dynamics.rhs`` forms it, term for term
    (a point mass by ``PointMass.acceleration_xyz``'s formula, -mu r / (r^2 |r|))."""
    if k20 == 0.0 and k22 == 0.0:
        r2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2]
        kk = -mu / (r2 * math.sqrt(r2))
        ax, ay, az = kk * y[0], kk * y[1], kk * y[2]
    else:
        ax, ay, az = _acc(y[0], y[1], y[2], mu, k20, k22, False, g)
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3] = ax + 2.0 * w * y[4] + w * w * y[0]
    out[4] = ay - 2.0 * w * y[3] + w * w * y[1]
    out[5] = az


def _stage(y, k, a, st, h, out):
    """out = y + h (sum_j a[st, j] k[j]) over j < st, left to right (Hairer's order; a
    zero coefficient adds an exact zero); the first stage as he writes it, y + h a21 k1."""
    if st == 1:
        for i in range(6):
            out[i] = y[i] + h * a[1, 0] * k[0, i]
        return
    for i in range(6):
        acc = 0.0
        for j in range(st):
            acc += a[st, j] * k[j, i]
        out[i] = y[i] + h * acc


def trajectory(y0, t_end, rtol, atol, mu, k20, k22, w, inv_axes2, r_esc2, a, b, e5):
    """Hairer's DOP853 (``dop853.f`` as ``scipy.integrate.ode`` runs it), every accepted
    step recorded, stopped at the first step inside the ellipsoid or beyond the escape
    sphere; compiled.

    The same algorithm step for step: Hairer's initial step (``hinit``), his error
    estimate (the 5th- and 3rd-order norms, scalar tolerances) and step rule with
    scipy's parameters (safety 0.9, 0.3 <= h_new / h <= 6, beta 0, h_max the whole
    span), the last step stretched to the end when within 1 % of it, the stiffness
    test every 1,000 accepted steps. The right-hand side is :func:`_rhs_into`.

    Parameters
    ----------
    y0 : ndarray (6,)
        Initial state, rotating frame [m, m/s].
    t_end : float
        End time [s] (> 0); the start is 0.
    rtol, atol : float
        Scalar tolerances.
    mu, k20, k22, w : float
        The field's constants and the frame's spin (as :func:`derivative_points`).
    inv_axes2 : ndarray (3,)
        1 / a^2, 1 / b^2, 1 / c^2 of the ellipsoid [1/m^2] (the impact test).
    r_esc2 : float
        The escape sphere's radius squared [m^2].
    a, b, e5 : ndarray
        DOP853's tableau as :func:`tableau` gives it (12 x 12, 12, 13).

    Returns
    -------
    t : ndarray (n,)
        The nodes [s]: 0, then every accepted step.
    y : ndarray (n, 6)
        The states at the nodes.
    nfev : int
        Right-hand-side evaluations.
    status : int
        1: t_end reached or an event; -3: the step fell below 10 roundings of t (Hairer's
        IDID -3); -4: the problem looks stiff (IDID -4).
    event : int
        0 none, 1 impact (the last node inside the ellipsoid), 2 escape (beyond the
        sphere).
    """
    bhh1 = 0.244094488188976377952755905512
    bhh2 = 0.733846688281611857341361741547
    bhh3 = 0.220588235294117647058823529412e-1
    uround = 2.220446049250313e-16  # scipy's C translation; Hairer's Fortran 2.3e-16
    safe, facc1, facc2, expo1 = 0.9, 1.0 / 0.3, 1.0 / 6.0, 1.0 / 8.0
    n = 6
    cap = 1024
    ts = np.empty(cap)
    ys = np.empty((cap, 6))
    ts[0] = 0.0
    ys[0] = y0
    m = 1
    g = np.empty((3, 3))
    k = np.empty((12, 6))
    y = y0.copy()
    y1 = np.empty(6)
    k5 = np.empty(6)
    f_new = np.empty(6)
    _rhs1(y, k[0], mu, k20, k22, w, g)
    nfev = 1
    x = 0.0
    hmax = t_end
    # hinit: h such that h^8 max(|f0|, |f'|) = 0.01 in the error norm
    dnf = 0.0
    dny = 0.0
    for i in range(n):
        sk = atol + rtol * abs(y[i])
        dnf += (k[0, i] / sk) ** 2
        dny += (y[i] / sk) ** 2
    h = 1.0e-6 if (dnf <= 1.0e-10 or dny <= 1.0e-10) else math.sqrt(dny / dnf) * 0.01
    h = min(h, hmax)
    for i in range(n):
        y1[i] = y[i] + h * k[0, i]
    _rhs1(y1, f_new, mu, k20, k22, w, g)
    nfev += 1
    der2 = 0.0
    for i in range(n):
        sk = atol + rtol * abs(y[i])
        der2 += ((f_new[i] - k[0, i]) / sk) ** 2
    der2 = math.sqrt(der2) / h
    der12 = max(abs(der2), math.sqrt(dnf))
    h1 = max(1.0e-6, abs(h) * 1.0e-3) if der12 <= 1.0e-15 else (0.01 / der12) ** (1.0 / 8.0)
    h = min(100.0 * abs(h), h1, hmax)
    reject = False  # beta = 0: no Lund stabilisation (facold unused)
    last = False
    naccpt = 0
    iasti = 0
    nonsti = 0
    while True:
        if 0.1 * abs(h) <= abs(x) * uround:
            return ts[:m].copy(), ys[:m].copy(), nfev, -3, 0
        if x + 1.01 * h - t_end > 0.0:
            h = t_end - x
            last = True
        for st in range(1, 12):
            _stage1(y, k, a, st, h, y1)
            _rhs1(y1, k[st], mu, k20, k22, w, g)
        nfev += 11
        xph = x + h
        err = 0.0
        err2 = 0.0
        for i in range(n):
            inc = 0.0
            for j in range(12):
                inc += b[j] * k[j, i]
            k5[i] = y[i] + h * inc
            sk = atol + rtol * max(abs(y[i]), abs(k5[i]))
            e = inc - bhh1 * k[0, i] - bhh2 * k[8, i] - bhh3 * k[11, i]
            err2 += (e / sk) ** 2
            e = 0.0
            for j in range(12):
                e += e5[j] * k[j, i]
            err += (e / sk) ** 2
        deno = err + 0.01 * err2
        if deno <= 0.0:
            deno = 1.0
        err = abs(h) * err * math.sqrt(1.0 / (n * deno))
        fac11 = err**expo1
        fac = max(facc2, min(facc1, fac11 / safe))
        hnew = h / fac
        if err <= 1.0:
            naccpt += 1
            _rhs1(k5, f_new, mu, k20, k22, w, g)
            nfev += 1
            if naccpt % 1000 == 0 or iasti > 0:  # Hairer's stiffness test
                stnum = 0.0
                stden = 0.0
                for i in range(n):
                    stnum += (f_new[i] - k[11, i]) ** 2
                    stden += (k5[i] - y1[i]) ** 2
                if stden > 0.0 and h * math.sqrt(stnum / stden) > 6.1:
                    nonsti = 0
                    iasti += 1
                    if iasti == 15:
                        return ts[:m].copy(), ys[:m].copy(), nfev, -4, 0
                else:
                    nonsti += 1
                    if nonsti == 6:
                        iasti = 0
            for i in range(n):
                k[0, i] = f_new[i]
                y[i] = k5[i]
            x = xph
            if m == cap:
                cap *= 2
                t_more = np.empty(cap)
                y_more = np.empty((cap, 6))
                t_more[:m] = ts[:m]
                y_more[:m] = ys[:m]
                ts, ys = t_more, y_more
            ts[m] = x
            ys[m] = y
            m += 1
            s = y[0] * y[0] * inv_axes2[0] + y[1] * y[1] * inv_axes2[1]
            if s + y[2] * y[2] * inv_axes2[2] - 1.0 <= 0.0:
                return ts[:m].copy(), ys[:m].copy(), nfev, 1, 1
            if y[0] * y[0] + y[1] * y[1] + y[2] * y[2] - r_esc2 >= 0.0:
                return ts[:m].copy(), ys[:m].copy(), nfev, 1, 2
            if last:
                return ts[:m].copy(), ys[:m].copy(), nfev, 1, 0
            if abs(hnew) > hmax:
                hnew = hmax
            if reject:
                hnew = min(abs(hnew), abs(h))
            reject = False
        else:
            hnew = h / facc1  # scipy 1.17's C translation; Hairer: min(facc1, fac11/safe)
            reject = True
            last = False
        h = hnew


_acc = _acc_grad
_deriv = derivative_points
_stm = stm_derivative
_rhs1 = _rhs_into
_stage1 = _stage
_COMPILED: list = []
_TRAJECTORY: list = []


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


def compiled_trajectory():
    """:func:`trajectory` compiled by numba (cached), or None without numba.

    Returns
    -------
    callable or None
        The compiled kernel.
    """
    global _rhs1, _stage1
    if not _TRAJECTORY:
        if compiled() is None:  # binds _acc to its compiled form first
            _TRAJECTORY.append(None)
        else:
            _rhs1 = compile_or_none(_rhs_into, __file__)
            _stage1 = compile_or_none(_stage, __file__)
            _TRAJECTORY.append(compile_or_none(trajectory, __file__))
    return _TRAJECTORY[0]


def tableau():
    """DOP853's coefficients as scipy holds them: (a 12 x 12, b 12, c 12, e3 13, e5 13).

    Returns
    -------
    tuple of ndarray
        The arrays, contiguous float64, read-only (built once, shared by every caller).
    """
    return _tableau()


@functools.cache
def _tableau():
    from scipy.integrate._ivp import dop853_coefficients as co

    n = co.N_STAGES
    out = tuple(
        np.array(x, dtype=float, order="C") for x in (co.A[:n, :n], co.B, co.C[:n], co.E3, co.E5)
    )
    for x in out:
        x.flags.writeable = False
    return out


__all__ = [
    "compiled",
    "compiled_trajectory",
    "derivative_points",
    "integrate",
    "stm_derivative",
    "tableau",
    "trajectory",
]
