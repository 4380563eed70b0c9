"""Cramér-Rao bound and PDOP for range-only positioning.

Ranges r_i = |x - p_i| + n_i with independent n_i ~ N(0, sigma_i^2). With u_i the unit
vector from anchor p_i to the target x, the Fisher information is

    J = sum_i u_i u_i^T / sigma_i^2        (3, 3) [1/m^2]

and any unbiased estimator has cov >= J^-1, so crlb_m = sqrt(tr J^-1) bounds its RMS
position error. PDOP = sqrt(tr((H^T H)^-1)) with H the (M, 3) matrix of rows u_i^T, so
crlb_m = sigma * PDOP when every sigma_i = sigma.

Shapes broadcast over leading batch axes: target (..., 3), anchors (..., M, 3) [m], same
frame (body frame in relaysim). Degenerate geometry (J singular to within
``max_condition``: collinear anchors, target in the anchors' plane with 3 anchors, fewer
than 3 anchors) gives status "degenerate" and an infinite bound, never NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_MAX_CONDITION = 1e12
"""Condition number of J (= cond(H)^2) from which on a fix is degenerate: a fix is
accepted only while cond(J) < max_condition."""


def unit_vectors(target_m: np.ndarray, anchors_m: np.ndarray) -> np.ndarray:
    """Unit vectors anchor -> target, (..., M, 3); zero where target == anchor.

    Parameters
    ----------
    target_m : array_like (..., 3)
        Target position(s) [m].
    anchors_m : array_like (..., M, 3)
        Anchor positions [m], same frame as the target.

    Returns
    -------
    ndarray (..., M, 3)
        u_i = (x - p_i) / |x - p_i| [-]; zero rows where the target is on an anchor.
    """
    d = np.asarray(target_m, dtype=float)[..., None, :] - np.asarray(anchors_m, dtype=float)
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    return np.divide(d, n, out=np.zeros_like(d), where=n > 0.0)


def fisher_information(
    target_m: np.ndarray, anchors_m: np.ndarray, range_sigma_m: np.ndarray | float
) -> np.ndarray:
    """J = sum_i u_i u_i^T / sigma_i^2, (..., 3, 3) [1/m^2]; sigma scalar or (..., M) [m].

    Parameters
    ----------
    target_m : array_like (..., 3)
        Target position(s) [m].
    anchors_m : array_like (..., M, 3)
        Anchor positions [m], same frame as the target.
    range_sigma_m : float or array_like (..., M)
        Range noise standard deviations sigma_i [m].

    Returns
    -------
    ndarray (..., 3, 3)
        Fisher information J [1/m^2].
    """
    u = unit_vectors(target_m, anchors_m)
    w = 1.0 / np.broadcast_to(np.asarray(range_sigma_m, dtype=float), u.shape[:-1]) ** 2
    return np.einsum("...m,...mi,...mj->...ij", w, u, u)


@dataclass(frozen=True)
class BoundResult:
    """CRLB of one or many fixes; arrays have the batch shape (...) of the inputs.

    cov_m2 (..., 3, 3) is J^-1 [m^2] (inf where degenerate); crlb_m = sqrt(tr J^-1) [m];
    pdop (dimensionless); condition = cond(J); status "ok" or "degenerate" (per fix).

    Parameters
    ----------
    fisher : ndarray (..., 3, 3)
        Fisher information J [1/m^2].
    cov_m2 : ndarray (..., 3, 3)
        J^-1 [m^2]; inf where degenerate.
    crlb_m : ndarray (...)
        sqrt(tr J^-1) [m]; inf where degenerate.
    pdop : ndarray (...)
        sqrt(tr (H^T H)^-1) [-]; inf where degenerate.
    condition : ndarray (...)
        cond(J) [-]; inf where degenerate.
    status : ndarray of str (...)
        "ok" or "degenerate", per fix.
    """

    fisher: np.ndarray
    cov_m2: np.ndarray
    crlb_m: np.ndarray
    pdop: np.ndarray
    condition: np.ndarray
    status: np.ndarray


def sym3_eigenvalues(m: np.ndarray) -> np.ndarray:
    """Eigenvalues of symmetric positive semi-definite 3x3 matrices (..., 3, 3), ascending.

    Closed form: the largest root of the characteristic cubic by the trigonometric
    formula (well conditioned), then the other two from their sum tr - l_max and product
    det / l_max, the smallest as product / middle. Unlike the plain trigonometric formula
    (error ~sqrt(eps) at repeated roots), the absolute error stays ~eps x l_max^2 / l_mid,
    so condition numbers up to ~1e14 are resolved; ~10x faster than np.linalg.eigvalsh
    on stacked matrices.

    Parameters
    ----------
    m : ndarray (..., 3, 3)
        Symmetric positive semi-definite matrices (only the upper triangle is read).

    Returns
    -------
    ndarray (..., 3)
        Eigenvalues (l_min, l_mid, l_max), ascending, in the units of m.
    """
    a, b, c = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    d, e, f = m[..., 1, 1], m[..., 1, 2], m[..., 2, 2]
    tr = a + d + f
    q = tr / 3.0
    p1 = b * b + c * c + e * e
    aq, dq, fq = a - q, d - q, f - q
    p = np.sqrt((aq * aq + dq * dq + fq * fq + 2.0 * p1) / 6.0)
    ps = np.where(p > 0.0, p, 1.0)
    aq, dq, fq, bs, cs, es = aq / ps, dq / ps, fq / ps, b / ps, c / ps, e / ps
    det_b = aq * (dq * fq - es * es) - bs * (bs * fq - es * cs) + cs * (bs * es - dq * cs)
    phi = np.arccos(np.clip(0.5 * det_b, -1.0, 1.0)) / 3.0
    lmax = q + 2.0 * p * np.cos(phi)
    det = a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c)
    lsafe = np.where(lmax > 0.0, lmax, 1.0)
    s2 = np.maximum(tr - lmax, 0.0)  # l_mid + l_min
    # l_mid * l_min, >= 0 (PSD) and <= s2^2 / 4 (real roots): round-off outside that
    # range made l_min = q2 / l_mid exceed l_mid for rank-1 m (l_mid, l_min ~ eps)
    q2 = np.clip(det / lsafe, 0.0, 0.25 * s2 * s2)
    lmid = 0.5 * (s2 + np.sqrt(np.maximum(s2 * s2 - 4.0 * q2, 0.0)))
    lmin = np.where(lmid > 0.0, q2 / np.where(lmid > 0.0, lmid, 1.0), 0.0)
    return np.stack([lmin, lmid, lmax], axis=-1)


def _inverse_trace_sym(m: np.ndarray, max_condition: float):
    """(tr m^-1, cond m, ok) for symmetric PSD (..., 3, 3); tr = inf where not ok."""
    lam = sym3_eigenvalues(m)
    lmax = lam[..., -1]
    lmin = lam[..., 0]
    ok = (lmax > 0.0) & (lmin * max_condition > lmax)
    safe = np.where(ok[..., None], lam, 1.0)
    tr = np.where(ok, np.sum(1.0 / safe, axis=-1), np.inf)
    cond = np.where(ok, lmax / np.where(ok, lmin, 1.0), np.inf)
    return tr, cond, ok


def pdop(
    target_m: np.ndarray, anchors_m: np.ndarray, max_condition: float = DEFAULT_MAX_CONDITION
) -> np.ndarray:
    """PDOP = sqrt(tr((H^T H)^-1)) (...,), inf for degenerate geometry.

    Parameters
    ----------
    target_m : array_like (..., 3)
        Target position(s) [m].
    anchors_m : array_like (..., M, 3)
        Anchor positions [m], same frame as the target.
    max_condition : float, default DEFAULT_MAX_CONDITION
        H^T H is degenerate from this condition number on.

    Returns
    -------
    ndarray (...)
        PDOP [-]; inf where degenerate.
    """
    u = unit_vectors(target_m, anchors_m)
    tr, _, _ = _inverse_trace_sym(np.einsum("...mi,...mj->...ij", u, u), max_condition)
    return np.sqrt(tr)


def range_crlb(
    target_m: np.ndarray,
    anchors_m: np.ndarray,
    range_sigma_m: np.ndarray | float,
    max_condition: float = DEFAULT_MAX_CONDITION,
) -> BoundResult:
    """Cramér-Rao bound of range-only positioning of target (..., 3) from anchors (..., M, 3).

    Parameters
    ----------
    target_m : array_like (..., 3)
        Target position(s) [m].
    anchors_m : array_like (..., M, 3)
        Anchor positions [m], same frame as the target.
    range_sigma_m : float or array_like (..., M)
        Range noise standard deviation [m], > 0.
    max_condition : float, default DEFAULT_MAX_CONDITION
        J is degenerate from this condition number on.

    Returns
    -------
    BoundResult
        J, J^-1, the bound, PDOP, condition number and status, with the batch shape.

    Raises
    ------
    ValueError
        If any range_sigma_m is not > 0.
    """
    sig = np.asarray(range_sigma_m, dtype=float)
    if np.any(sig <= 0.0):
        raise ValueError(f"range_sigma_m must be > 0, got {range_sigma_m!r}")
    j = fisher_information(target_m, anchors_m, sig)
    tr, cond, ok = _inverse_trace_sym(j, max_condition)
    eye = np.broadcast_to(np.eye(3), j.shape)
    j_safe = np.where(ok[..., None, None], j, eye)
    cov = np.where(ok[..., None, None], np.linalg.inv(j_safe), np.inf)
    u = unit_vectors(target_m, anchors_m)
    tr_h, _, _ = _inverse_trace_sym(np.einsum("...mi,...mj->...ij", u, u), max_condition)
    return BoundResult(
        fisher=j,
        cov_m2=cov,
        crlb_m=np.sqrt(tr),
        pdop=np.sqrt(tr_h),
        condition=cond,
        status=np.where(ok, "ok", "degenerate"),
    )


__all__ = [
    "DEFAULT_MAX_CONDITION",
    "BoundResult",
    "unit_vectors",
    "fisher_information",
    "pdop",
    "range_crlb",
    "sym3_eigenvalues",
]
