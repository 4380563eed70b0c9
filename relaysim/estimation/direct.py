"""Direct (non-iterative) trilateration: the three-sphere intersection and linear least
squares, vectorised over a batch of fixes.

- three spheres: the closed-form intersection of the spheres about three anchors; its
  two mirror solutions are told apart by a prior point or a prior normal.
- ``lls``: linear least squares with reference anchor 1 (seed 000 eqs. 2-3 with eq. 4
  corrected): A = [p_i - p_1], b = 1/2 (|p_i - p_1|^2 + r_1^2 - r_i^2), A (x - p_1) = b;
  needs >= 4 anchors not in one plane, and uses the three-sphere solution with exactly 3.

Both also give the initial guess of :func:`relaysim.estimation.trilateration.gauss_newton_batch`.
"""

from __future__ import annotations

import numpy as np

from .bounds import DEFAULT_MAX_CONDITION, _inverse_trace_sym
from .fixes import BatchFixResult, _check, _chunked, _finish, _too_few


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


__all__ = ["three_sphere_batch", "lls_batch"]
