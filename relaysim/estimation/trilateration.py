"""Trilateration from ranges: linear least squares, Gauss-Newton, scipy fallback.

Anchors p_i (known positions) and ranges r_i to an unknown point x, all in one frame
(the body frame in relaysim) [m]. Batch functions take anchors (B, M, 3) and ranges
(B, M) and return (B, 3) fixes, fully vectorised; single-fix wrappers take (M, 3), (M,).

- ``lls``: linear least squares with reference anchor 1 (seed 000 eqs. 2-3 with eq. 4
  corrected): A = [p_i - p_1], b = 1/2 (|p_i - p_1|^2 + r_1^2 - r_i^2), A (x - p_1) = b.
  Needs >= 4 anchors not in one plane; with exactly 3 it uses the closed-form
  intersection of three spheres, whose two mirror solutions are told apart by a prior.
- ``gauss-newton``: seed 000 eqs. 5-12, R_{k+1} = R_k - (J^T J)^-1 J^T f, a fixed number
  of iterations or until the step is below ``tol_m``. The initial guess is given (the
  previous fix), else the three-sphere solution on the first 3 anchors when a prior is
  given, else the LLS solution.
- ``least-squares``: scipy.optimize.least_squares (Levenberg-Marquardt, or trf), one fix
  at a time: the fallback for bad geometry and the cross-check of the batch solver.

A fix is never NaN: degenerate geometry (collinear/coplanar anchors for LLS, the target
in the anchors' plane, condition number above ``max_condition``), fewer than 3 ranges or
no convergence give a status other than "ok" and a finite (unusable) position.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..physics.registry import lookup
from .bounds import DEFAULT_MAX_CONDITION, _inverse_trace_sym
from .fixes import BatchFixResult, FixResult, _check, _concat, _finish, _too_few
from .least_squares import least_squares_fix


def _solve_sym3(m: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Solve symmetric 3x3 systems m (B, 3, 3) y = g (B, 3) by the adjugate; 0 if singular."""
    a, b, c = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    d, e, f = m[:, 1, 1], m[:, 1, 2], m[:, 2, 2]
    c11 = d * f - e * e
    c12 = c * e - b * f
    c13 = b * e - c * d
    c22 = a * f - c * c
    c23 = b * c - a * e
    c33 = a * d - b * b
    det = a * c11 + b * c12 + c * c13
    scale = np.abs(a * d * f) + 1e-300
    good = np.abs(det) > 1e-14 * scale
    inv_det = np.where(good, 1.0 / np.where(good, det, 1.0), 0.0)
    g0, g1, g2 = g[:, 0], g[:, 1], g[:, 2]
    return np.stack(
        [
            (c11 * g0 + c12 * g1 + c13 * g2) * inv_det,
            (c12 * g0 + c22 * g1 + c23 * g2) * inv_det,
            (c13 * g0 + c23 * g1 + c33 * g2) * inv_det,
        ],
        axis=-1,
    )


def three_sphere_batch(
    anchors_m: np.ndarray,
    ranges_m: np.ndarray,
    prior_r_m: np.ndarray | None = None,
    prior_normal: np.ndarray | None = None,
    range_sigma_m: float | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
) -> BatchFixResult:
    """Closed-form intersection of the spheres about the first 3 anchors, (B, 3) fixes.

    Of the two mirror solutions (either side of the anchors' plane) it keeps the one
    nearer prior_r_m (B, 3) or (3,), or on the side of the plane that prior_normal (B, 3)
    or (3,) points to; with neither, status "degenerate" (ambiguous). Where noise makes
    the spheres miss each other the in-plane point is returned (status "ok").
    Collinear first anchors give status "degenerate".

    Parameters
    ----------
    anchors_m : array_like (B, M, 3)
        Anchor positions [m].
    ranges_m : array_like (B, M)
        Measured ranges [m].
    prior_r_m : array_like (B, 3) or (3,), optional
        A point near the true position [m], picking the three-sphere mirror solution.
    prior_normal : array_like (B, 3) or (3,), optional
        A direction pointing to the side of the anchors' plane the target is on.
    range_sigma_m : float, optional
        Range noise standard deviation [m], for ``crlb_m``.
    max_condition : float, default DEFAULT_MAX_CONDITION
        A fix is "degenerate" from this condition number of H^T H on.

    Returns
    -------
    BatchFixResult
        Method "three-sphere", iterations 0; "too-few-anchors" for M < 3.

    Raises
    ------
    ValueError
        If the anchors are not (B, M, 3) or the ranges not (B, M).
    """
    p, r = _check(anchors_m, ranges_m)
    if p.shape[1] < 3:
        return _too_few("three-sphere", p, r, None, range_sigma_m, 3)
    p1, p2, p3 = p[:, 0], p[:, 1], p[:, 2]
    r1, r2, r3 = r[:, 0], r[:, 1], r[:, 2]
    d21 = p2 - p1
    dd = np.linalg.norm(d21, axis=-1)
    ex = d21 / np.maximum(dd, 1e-300)[:, None]
    d31 = p3 - p1
    i = np.sum(ex * d31, axis=-1)
    ey_raw = d31 - i[:, None] * ex
    j = np.linalg.norm(ey_raw, axis=-1)
    collinear = j <= 1e-9 * np.maximum(dd, np.linalg.norm(d31, axis=-1))
    ey = ey_raw / np.where(collinear, 1.0, j)[:, None]
    ez = np.cross(ex, ey)
    jj = np.where(collinear, 1.0, j)
    x = (r1**2 - r2**2 + dd**2) / (2.0 * np.maximum(dd, 1e-300))
    y = (r1**2 - r3**2 + i**2 + j**2) / (2.0 * jj) - i * x / jj
    z = np.sqrt(np.maximum(r1**2 - x**2 - y**2, 0.0))
    base = p1 + x[:, None] * ex + y[:, None] * ey
    sign = np.ones_like(z)
    status = np.full(p.shape[0], "ok", dtype="<U16")
    msg = ""
    if prior_r_m is not None:
        pr = np.broadcast_to(np.asarray(prior_r_m, dtype=float), base.shape)
        sign = np.where(np.sum((pr - base) * ez, axis=-1) >= 0.0, 1.0, -1.0)
    elif prior_normal is not None:
        nr = np.broadcast_to(np.asarray(prior_normal, dtype=float), base.shape)
        sign = np.where(np.sum(nr * ez, axis=-1) >= 0.0, 1.0, -1.0)
    else:
        status[z > 0.0] = "degenerate"
        msg = "two mirror solutions: give prior_r_m or prior_normal"
    status[collinear] = "degenerate"
    if np.any(collinear):
        msg = "anchors collinear: the three spheres meet in a circle"
    xs = base + (sign * z)[:, None] * ez
    return _finish(
        "three-sphere",
        xs,
        p,
        r,
        np.zeros(p.shape[0], dtype=int),
        status,
        msg,
        range_sigma_m,
        max_condition,
    )


def _lls_impl(
    p: np.ndarray,
    r: np.ndarray,
    prior_r_m: np.ndarray | None = None,
    prior_normal: np.ndarray | None = None,
    range_sigma_m: float | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
) -> BatchFixResult:
    m = p.shape[1]
    if m < 3:
        return _too_few("lls", p, r, None, range_sigma_m, 3)
    if m == 3:
        res = three_sphere_batch(p, r, prior_r_m, prior_normal, range_sigma_m, max_condition)
        return BatchFixResult(**{**res.__dict__, "method": "lls"})
    a = p[:, 1:] - p[:, :1]
    b = 0.5 * (np.sum(a * a, axis=-1) + r[:, :1] ** 2 - r[:, 1:] ** 2)
    n = np.einsum("bki,bkj->bij", a, a)
    g = np.einsum("bki,bk->bi", a, b)
    _, _, well = _inverse_trace_sym(n, max_condition)
    x = p[:, 0] + _solve_sym3(n, g)
    status = np.where(well, "ok", "degenerate").astype("<U16")
    msg = ""
    if not np.all(well):
        msg = "anchors coplanar or collinear: A^T A singular (use >= 4 non-coplanar anchors)"
    return _finish(
        "lls",
        x,
        p,
        r,
        np.zeros(p.shape[0], dtype=int),
        status,
        msg,
        range_sigma_m,
        max_condition,
    )


def _gauss_newton_impl(
    p: np.ndarray,
    r: np.ndarray,
    x0_m: np.ndarray | None,
    prior_r_m: np.ndarray | None,
    prior_normal: np.ndarray | None,
    iterations: int | None,
    tol_m: float,
    max_iterations: int,
    range_sigma_m: float | None,
    max_condition: float,
) -> BatchFixResult:
    bsz, m = p.shape[:2]
    if m < 3:
        return _too_few("gauss-newton", p, r, x0_m, range_sigma_m, 3)
    if x0_m is not None:
        x = np.broadcast_to(np.asarray(x0_m, dtype=float), (bsz, 3)).copy()
    elif prior_r_m is not None or prior_normal is not None or m == 3:
        x = three_sphere_batch(p[:, :3], r[:, :3], prior_r_m, prior_normal).position_m
    else:
        x = _lls_impl(p, r).position_m
    centre = p.mean(axis=1)
    # Centred coordinates (round-off), components laid out (M, B) so that the sums over
    # anchors are row additions: this loop is the hot path of the Monte Carlo.
    px, py, pz = (np.ascontiguousarray((p[..., k] - centre[:, k : k + 1]).T) for k in range(3))
    rt = np.ascontiguousarray(r.T)
    xx, xy, xz = (np.ascontiguousarray(x[:, k] - centre[:, k]) for k in range(3))
    n_iter = max_iterations if iterations is None else int(iterations)
    iters = np.full(bsz, n_iter, dtype=int)
    active = None  # all fixes
    for k in range(n_iter):
        if active is None:
            qx, qy, qz, ra, cx, cy, cz = px, py, pz, rt, xx, xy, xz
        else:
            qx, qy, qz, ra = px[:, active], py[:, active], pz[:, active], rt[:, active]
            cx, cy, cz = xx[active], xy[active], xz[active]
        dx, dy, dz = cx - qx, cy - qy, cz - qz
        rho = np.sqrt(dx * dx + dy * dy + dz * dz)
        inv = 1.0 / np.maximum(rho, 1e-300)
        ux, uy, uz = dx * inv, dy * inv, dz * inv
        fr = rho - ra
        m = np.empty((cx.shape[0], 3, 3))
        m[:, 0, 0] = (ux * ux).sum(0)
        m[:, 0, 1] = m[:, 1, 0] = (ux * uy).sum(0)
        m[:, 0, 2] = m[:, 2, 0] = (ux * uz).sum(0)
        m[:, 1, 1] = (uy * uy).sum(0)
        m[:, 1, 2] = m[:, 2, 1] = (uy * uz).sum(0)
        m[:, 2, 2] = (uz * uz).sum(0)
        g = np.stack([(ux * fr).sum(0), (uy * fr).sum(0), (uz * fr).sum(0)], axis=-1)
        step = _solve_sym3(m, g)
        if active is None:
            xx, xy, xz = xx - step[:, 0], xy - step[:, 1], xz - step[:, 2]
        else:
            xx[active] -= step[:, 0]
            xy[active] -= step[:, 1]
            xz[active] -= step[:, 2]
        if iterations is None:
            done = np.sum(step * step, axis=-1) <= tol_m * tol_m
            idx = np.arange(bsz) if active is None else active
            iters[idx[done]] = k + 1
            active = idx[~done]
            if active.size == 0:
                break
    x = np.stack([xx, xy, xz], axis=-1)
    status = np.full(bsz, "ok", dtype="<U16")
    msg = ""
    if iterations is None and active is not None and active.size:
        status[active] = "not-converged"
        msg = f"step still above {tol_m:g} m after {max_iterations} iterations"
    return _finish(
        "gauss-newton", x + centre, p, r, iters, status, msg, range_sigma_m, max_condition
    )


CHUNK_FIXES = 4096
"""Fixes per chunk of the batch solvers: keeps the work arrays in cache (about 3x faster
than one pass over a large batch, whose fresh arrays cost page faults)."""


def _chunked(impl, anchors_m, ranges_m, per_fix: dict, kwargs: dict, workers: int):
    """Run impl on chunks of CHUNK_FIXES fixes (in `workers` threads) and concatenate.

    per_fix: keyword arrays with a leading batch axis (B, 3) to be split with the fixes.
    """
    p, r = _check(anchors_m, ranges_m)
    bsz = p.shape[0]
    per = {
        k: (None if v is None else np.broadcast_to(np.asarray(v, dtype=float), (bsz, 3)))
        for k, v in per_fix.items()
    }
    if bsz <= CHUNK_FIXES:
        return impl(p, r, **per, **kwargs)
    bounds = list(range(0, bsz, CHUNK_FIXES)) + [bsz]

    def run(i):
        lo, hi = bounds[i], bounds[i + 1]
        sub = {k: (None if v is None else v[lo:hi]) for k, v in per.items()}
        return impl(p[lo:hi], r[lo:hi], **sub, **kwargs)

    n = len(bounds) - 1
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            parts = list(pool.map(run, range(n)))
    else:
        parts = [run(i) for i in range(n)]
    return _concat(parts)


def gauss_newton_batch(
    anchors_m: np.ndarray,
    ranges_m: np.ndarray,
    x0_m: np.ndarray | None = None,
    iterations: int | None = None,
    tol_m: float = 1e-6,
    max_iterations: int = 50,
    prior_r_m: np.ndarray | None = None,
    prior_normal: np.ndarray | None = None,
    range_sigma_m: float | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
    workers: int = 1,
) -> BatchFixResult:
    """Gauss-Newton (seed 000 eqs. 5-12) on B fixes at once, (B, 3) fixes [m].

    Parameters
    ----------
    anchors_m : array_like (B, M, 3)
        Anchor positions [m].
    ranges_m : array_like (B, M)
        Measured ranges [m].
    x0_m : array_like (B, 3) or (3,), optional
        Initial guess [m]; else the three-sphere solution on the first 3 anchors when a
        prior is given or M == 3, else the LLS solution.
    iterations : int, optional
        A fixed count (status "ok" whatever the last step), or None to iterate each fix
        until its step is below tol_m.
    tol_m : float, default 1e-6
        Step size at which a fix has converged [m] (iterations None).
    max_iterations : int, default 50
        Iterations after which a fix still moving is "not-converged" (iterations None).
    prior_r_m : array_like (B, 3) or (3,), optional
        A point near the true position [m], picking the three-sphere mirror solution.
    prior_normal : array_like (B, 3) or (3,), optional
        A direction pointing to the side of the anchors' plane the target is on.
    range_sigma_m : float, optional
        Range noise standard deviation [m], for ``crlb_m``.
    max_condition : float, default DEFAULT_MAX_CONDITION
        A fix is "degenerate" from this condition number of H^T H on.
    workers : int, default 1
        workers > 1 runs chunks of :data:`CHUNK_FIXES` fixes in threads (numpy releases
        the GIL).

    Returns
    -------
    BatchFixResult
        Method "gauss-newton"; "too-few-anchors" for M < 3.

    Raises
    ------
    ValueError
        If the anchors are not (B, M, 3) or the ranges not (B, M).
    """
    return _chunked(
        _gauss_newton_impl,
        anchors_m,
        ranges_m,
        {"x0_m": x0_m, "prior_r_m": prior_r_m, "prior_normal": prior_normal},
        {
            "iterations": iterations,
            "tol_m": tol_m,
            "max_iterations": max_iterations,
            "range_sigma_m": range_sigma_m,
            "max_condition": max_condition,
        },
        workers,
    )


def lls_batch(
    anchors_m: np.ndarray,
    ranges_m: np.ndarray,
    prior_r_m: np.ndarray | None = None,
    prior_normal: np.ndarray | None = None,
    range_sigma_m: float | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
    workers: int = 1,
) -> BatchFixResult:
    """Linear least squares with reference anchor 1, (B, 3) fixes [m] (see module docstring).

    With exactly 3 anchors: :func:`three_sphere_batch` (the prior picks the mirror).
    Anchors in one plane (or on one line) make A^T A singular: status "degenerate".

    Parameters
    ----------
    anchors_m : array_like (B, M, 3)
        Anchor positions [m].
    ranges_m : array_like (B, M)
        Measured ranges [m].
    prior_r_m : array_like (B, 3) or (3,), optional
        A point near the true position [m], picking the three-sphere mirror solution.
    prior_normal : array_like (B, 3) or (3,), optional
        A direction pointing to the side of the anchors' plane the target is on.
    range_sigma_m : float, optional
        Range noise standard deviation [m], for ``crlb_m``.
    max_condition : float, default DEFAULT_MAX_CONDITION
        A fix is "degenerate" from this condition number of H^T H on.
    workers : int, default 1
        workers > 1 runs chunks of :data:`CHUNK_FIXES` fixes in threads.

    Returns
    -------
    BatchFixResult
        Method "lls", iterations 0; "too-few-anchors" for M < 3.

    Raises
    ------
    ValueError
        If the anchors are not (B, M, 3) or the ranges not (B, M).
    """
    return _chunked(
        _lls_impl,
        anchors_m,
        ranges_m,
        {"prior_r_m": prior_r_m, "prior_normal": prior_normal},
        {"range_sigma_m": range_sigma_m, "max_condition": max_condition},
        workers,
    )


FIX_METHODS: dict[str, Callable[..., BatchFixResult]] = {
    "lls": lls_batch,
    "gauss-newton": gauss_newton_batch,
}
"""Batch trilateration methods keyed by the scenario's ``fix_method`` string."""


def trilaterate(
    anchors_m: np.ndarray,
    ranges_m: np.ndarray,
    method: str = "gauss-newton",
    fallback: bool = True,
    **kwargs,
) -> FixResult:
    """One fix from anchors (M, 3) and ranges (M,) [m] by ``method`` (see FIX_METHODS).

    kwargs go to the batch method (x0_m, iterations, prior_r_m, prior_normal,
    range_sigma_m, ...; "lls" ignores the Gauss-Newton ones). With ``fallback``, a
    Gauss-Newton fix that did not converge is redone by Levenberg-Marquardt, started
    from the Gauss-Newton fix's last position.

    Parameters
    ----------
    anchors_m : array_like (M, 3)
        Anchor positions [m].
    ranges_m : array_like (M,)
        Measured ranges [m].
    method : str, default "gauss-newton"
        A key of :data:`FIX_METHODS`.
    fallback : bool, default True
        Redo a non-converged Gauss-Newton fix by :func:`least_squares_fix`.
    **kwargs
        Passed to the batch method; x0_m, prior_r_m and prior_normal are given as (3,).

    Returns
    -------
    FixResult
        The fix; after a fallback, method "least-squares" and a message starting
        "LM fallback: ".

    Raises
    ------
    UnknownNameError
        If ``method`` is not a fix method.
    """
    fn = lookup(FIX_METHODS, method, "fix method")
    p = np.asarray(anchors_m, dtype=float)[None]
    r = np.asarray(ranges_m, dtype=float)[None]
    if method == "lls":  # a direct method: no initial guess or iteration settings
        for key in ("x0_m", "iterations", "tol_m", "max_iterations"):
            kwargs.pop(key, None)
    for key in ("x0_m", "prior_r_m", "prior_normal"):
        if kwargs.get(key) is not None:
            kwargs[key] = np.asarray(kwargs[key], dtype=float).reshape(1, 3)
    res = fn(p, r, **kwargs).fix(0)
    if fallback and method == "gauss-newton" and res.status == "not-converged":
        lm = least_squares_fix(
            p[0],
            r[0],
            res.position_m,
            range_sigma_m=kwargs.get("range_sigma_m"),
            max_condition=kwargs.get("max_condition", DEFAULT_MAX_CONDITION),
        )
        return FixResult(**{**lm.__dict__, "message": f"LM fallback: {lm.message}"})
    return res


def trilaterate_batch(
    anchors_m: np.ndarray, ranges_m: np.ndarray, method: str = "gauss-newton", **kwargs
) -> BatchFixResult:
    """B fixes from anchors (B, M, 3) and ranges (B, M) [m] by ``method``.

    Parameters
    ----------
    anchors_m : array_like (B, M, 3)
        Anchor positions [m].
    ranges_m : array_like (B, M)
        Measured ranges [m].
    method : str, default "gauss-newton"
        A key of :data:`FIX_METHODS`.
    **kwargs
        Passed to the batch method (:func:`lls_batch` or :func:`gauss_newton_batch`).

    Returns
    -------
    BatchFixResult
        The B fixes.

    Raises
    ------
    UnknownNameError
        If ``method`` is not a fix method.
    ValueError
        If the anchors are not (B, M, 3) or the ranges not (B, M).
    """
    fn = lookup(FIX_METHODS, method, "fix method")
    return fn(anchors_m, ranges_m, **kwargs)


__all__ = [
    "FIX_METHODS",
    "three_sphere_batch",
    "lls_batch",
    "gauss_newton_batch",
    "trilaterate",
    "trilaterate_batch",
]
