"""scipy.optimize.least_squares fixes: the fallback for bad geometry and the slow
reference the batch solvers of :mod:`relaysim.estimation.trilateration` are checked
against (one fix at a time)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from .bounds import DEFAULT_MAX_CONDITION
from .fixes import FixResult, _check, _finish, _too_few


def least_squares_fix(
    anchors_m: np.ndarray,
    ranges_m: np.ndarray,
    x0_m: np.ndarray,
    solver: str = "lm",
    range_sigma_m: float | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
    xtol: float = 1e-15,
) -> FixResult:
    """One fix by scipy.optimize.least_squares (solver "lm" or "trf") from x0_m (3,) [m].

    Parameters
    ----------
    anchors_m : array_like (M, 3)
        Anchor positions [m].
    ranges_m : array_like (M,)
        Measured ranges [m].
    x0_m : array_like (3,)
        Initial guess [m].
    solver : str, default "lm"
        scipy's ``method``: "lm" (Levenberg-Marquardt) or "trf".
    range_sigma_m : float, optional
        Range noise standard deviation [m], for ``crlb_m``.
    max_condition : float, default DEFAULT_MAX_CONDITION
        The fix is "degenerate" from this condition number of H^T H on.
    xtol : float, default 1e-15
        scipy's step tolerance.

    Returns
    -------
    FixResult
        Method "least-squares", iterations = function evaluations; status
        "too-few-anchors" (position x0_m) with fewer than 3 anchors, "not-converged" when
        scipy reports failure.
    """
    p = np.asarray(anchors_m, dtype=float)
    r = np.asarray(ranges_m, dtype=float)
    if p.shape[0] < 3:
        return _too_few("least-squares", p[None], r[None], x0_m, range_sigma_m, 3).fix(0)
    centre = p.mean(axis=0)
    pc = p - centre

    def resid(x):
        return np.linalg.norm(x - pc, axis=-1) - r

    def jac(x):
        d = x - pc
        return d / np.maximum(np.linalg.norm(d, axis=-1), 1e-300)[:, None]

    sol = least_squares(
        resid,
        np.asarray(x0_m, dtype=float) - centre,
        jac=jac,
        method=solver,
        xtol=xtol,
        ftol=1e-15,
        gtol=1e-15,
    )
    status = np.array(["ok" if sol.success else "not-converged"], dtype="<U16")
    res = _finish(
        "least-squares",
        (sol.x + centre)[None],
        p[None],
        r[None],
        np.array([sol.nfev]),
        status,
        "" if sol.success else sol.message,
        range_sigma_m,
        max_condition,
    )
    return res.fix(0)


def least_squares_batch(
    anchors_m: np.ndarray, ranges_m: np.ndarray, x0_m: np.ndarray, **kwargs
) -> list[FixResult]:
    """:func:`least_squares_fix` over B fixes (a Python loop: the slow reference).

    Parameters
    ----------
    anchors_m : array_like (B, M, 3)
        Anchor positions [m].
    ranges_m : array_like (B, M)
        Measured ranges [m].
    x0_m : array_like (B, 3) or (3,)
        Initial guesses [m].
    **kwargs
        Passed to :func:`least_squares_fix` (solver, range_sigma_m, max_condition, xtol).

    Returns
    -------
    list of FixResult
        B fixes, in order.

    Raises
    ------
    ValueError
        If the anchors are not (B, M, 3) or the ranges not (B, M).
    """
    p, r = _check(anchors_m, ranges_m)
    x0 = np.broadcast_to(np.asarray(x0_m, dtype=float), (p.shape[0], 3))
    return [least_squares_fix(p[i], r[i], x0[i], **kwargs) for i in range(p.shape[0])]


__all__ = ["least_squares_fix", "least_squares_batch"]
