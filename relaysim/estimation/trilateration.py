"""Trilateration from ranges: linear least squares, Gauss-Newton, scipy fallback.

Anchors p_i (known positions) and ranges r_i to an unknown point x, all in one frame
(the body frame in relaysim) [m]. Batch functions take anchors (B, M, 3) and ranges
(B, M) and return (B, 3) fixes, fully vectorised; single-fix wrappers take (M, 3), (M,).
This module is the entry point (:data:`FIX_METHODS`, :func:`trilaterate`); the methods
live beside it:

- ``lls``: linear least squares with reference anchor 1, and the closed-form
  intersection of three spheres (:mod:`relaysim.estimation.direct`).
- ``gauss-newton``: seed 000 eqs. 5-12, R_{k+1} = R_k - (J^T J)^-1 J^T f, a fixed number
  of iterations or until the step is below ``tol_m``. The initial guess is given (the
  previous fix), else the three-sphere solution on the first 3 anchors when a prior is
  given, else the LLS solution.
- ``least-squares``: scipy.optimize.least_squares (Levenberg-Marquardt, or trf), one fix
  at a time: the fallback for bad geometry and the cross-check of the batch solver
  (:mod:`relaysim.estimation.least_squares`).

A fix is never NaN: degenerate geometry (collinear/coplanar anchors for LLS, the target
in the anchors' plane, condition number above ``max_condition``), fewer than 3 ranges or
no convergence give a status other than "ok" and a finite (unusable) position.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..physics.registry import lookup
from .bounds import DEFAULT_MAX_CONDITION
from .direct import _lls_impl, _solve_sym3, lls_batch, three_sphere_batch
from .fixes import BatchFixResult, FixResult, _chunked, _finish, _too_few
from .least_squares import least_squares_fix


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
