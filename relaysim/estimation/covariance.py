"""Covariance algebra shared by the filters and linear covariance analysis.

Whitening of a measurement with correlated noise, the Joseph-form update (valid for any
gain, so also for a suboptimal one as in linear covariance analysis), symmetrisation,
the chi-square threshold of the innovation gate, and a Cholesky factorisation that checks
positive definiteness and, when it fails, mends the covariance by a named recovery
(:data:`RECOVERIES`) and says what it did, or raises :class:`CovarianceError` with the
epoch.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.linalg import solve_triangular
from scipy.stats import chi2

DEFAULT_GATE_PROBABILITY = 0.9999
"""Chi-square probability of the innovation gate: a measurement whose NIS exceeds the
quantile of its dimension at this probability is edited (≈ 3.9 sigma in one dimension)."""

EIGENVALUE_FLOOR = 1e-12
"""Smallest eigenvalue kept by the "floor" recovery, relative to the variances (the
covariance is scaled to unit diagonal first, so the floor is unit-free)."""


class CovarianceError(RuntimeError):
    """A covariance is not positive definite and the recovery policy could not mend it."""


def symmetrize(p: np.ndarray) -> np.ndarray:
    """(P + Pᵀ) / 2.

    Parameters
    ----------
    p : ndarray (n, n)
        A nearly symmetric matrix.

    Returns
    -------
    ndarray (n, n)
        Its symmetric part.
    """
    return 0.5 * (p + p.T)


def joseph_update(p: np.ndarray, k: np.ndarray, h: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(I − KH) P (I − KH)ᵀ + K R Kᵀ, symmetrised: the update valid for any gain K.

    Parameters
    ----------
    p : ndarray (n, n)
        Prior covariance.
    k : ndarray (n, m)
        Gain.
    h : ndarray (m, n)
        Measurement Jacobian.
    r : ndarray (m, m)
        Measurement noise covariance.

    Returns
    -------
    ndarray (n, n)
        Posterior covariance.
    """
    a = np.eye(p.shape[0]) - k @ h
    return symmetrize(a @ p @ a.T + k @ r @ k.T)


def gate_threshold(dim: int, probability: float | None = DEFAULT_GATE_PROBABILITY) -> float:
    """NIS above which a measurement of this dimension is edited.

    Parameters
    ----------
    dim : int
        Measurement dimension.
    probability : float or None, default DEFAULT_GATE_PROBABILITY
        Chi-square probability in (0, 1); None disables the gate (infinite threshold).

    Returns
    -------
    float
        chi2.ppf(probability, dim), or inf.
    """
    if probability is None:
        return math.inf
    return _chi2_quantile(int(dim), float(probability))


@functools.lru_cache(maxsize=256)
def _chi2_quantile(dim: int, probability: float) -> float:
    """chi2.ppf, cached: a filter asks for the same gate at every update (0.3 ms a call)."""
    return float(chi2.ppf(probability, dim))


def _floor(p):
    s = np.sqrt(np.maximum(np.abs(np.diag(p)), np.finfo(float).tiny))
    w, v = np.linalg.eigh(p / np.outer(s, s))
    return symmetrize(np.outer(s, s) * ((v * np.maximum(w, EIGENVALUE_FLOOR)) @ v.T))


def _jitter(p):
    d = np.diag(np.maximum(np.abs(np.diag(p)), np.finfo(float).tiny))
    for exponent in range(-12, 0):
        trial = p + 10.0**exponent * d
        if np.all(np.linalg.eigvalsh(trial) > 0.0):
            return trial
    return p


RECOVERIES = {"floor": _floor, "jitter": _jitter, "none": None}
"""Positive-definiteness recoveries: "floor" (eigenvalues of the unit-diagonal form raised
to :data:`EIGENVALUE_FLOOR`), "jitter" (the smallest 10^-12..10^-1 times the diagonal
that makes it positive), "none" (stop with the epoch)."""


def checked_cholesky(p: np.ndarray, recovery: str = "floor", t_s: float = math.nan):
    """Lower Cholesky factor of P, mending P first when it is not positive definite.

    Parameters
    ----------
    p : ndarray (n, n)
        Covariance.
    recovery : str, default "floor"
        One of :data:`RECOVERIES`.
    t_s : float, default nan
        Epoch [s], for the messages.

    Returns
    -------
    chol : ndarray (n, n)
        Lower factor L with L Lᵀ = P (the mended P).
    p : ndarray (n, n)
        The covariance used (P itself when no recovery was needed).
    note : str
        "" or what was done ("symmetrised", "floor: min eigenvalue -3.2e-05 ...").
    """
    try:
        return np.linalg.cholesky(p), p, ""
    except np.linalg.LinAlgError:
        pass
    ps = symmetrize(p)
    try:
        return np.linalg.cholesky(ps), ps, "symmetrised"
    except np.linalg.LinAlgError:
        pass
    w_min = float(np.linalg.eigvalsh(ps)[0])
    fix = RECOVERIES[recovery]
    if fix is not None:
        mended = fix(ps)
        try:
            chol = np.linalg.cholesky(mended)
            return chol, mended, f"{recovery}: min eigenvalue {w_min:.3g} mended"
        except np.linalg.LinAlgError:
            pass
    raise CovarianceError(
        f"covariance not positive definite at t = {t_s} s (min eigenvalue {w_min:.3g}; "
        f"recovery {recovery!r} could not mend it)"
    )


def whiten(y: np.ndarray, h: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Decorrelate a measurement: L⁻¹ y and L⁻¹ H with R = L Lᵀ, so the new R is I.

    Parameters
    ----------
    y : ndarray (m,)
        Innovation.
    h : ndarray (m, n)
        Measurement Jacobian.
    r : ndarray (m, m)
        Noise covariance, positive definite.

    Returns
    -------
    y_white : ndarray (m,)
        L⁻¹ y [-].
    h_white : ndarray (m, n)
        L⁻¹ H.
    """
    if np.count_nonzero(r - np.diag(np.diag(r))) == 0:
        w = 1.0 / np.sqrt(np.diag(r))
        return y * w, h * w[:, None]
    chol = np.linalg.cholesky(r)
    return (
        solve_triangular(chol, y, lower=True),
        solve_triangular(chol, h, lower=True),
    )
