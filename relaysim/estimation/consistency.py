"""Filter consistency: NEES and NIS against their chi-square bands.

For a consistent filter the normalised estimation error squared
NEES = eᵀ P⁻¹ e of a d-dimensional error e with the filter's covariance P is chi2(d),
and so is the normalised innovation squared NIS = yᵀ S⁻¹ y of a d-dimensional
innovation. Averaged over N independent runs at one epoch, N · mean ~ chi2(N d), so the
two-sided band of probability p for the ensemble mean is

    [chi2.ppf((1 − p)/2, N d) / N,  chi2.ppf((1 + p)/2, N d) / N]

(N = 1 gives the single-run band). :func:`consistency_check` counts the epochs whose
ensemble mean lies in its band (Bar-Shalom, Li & Kirubarajan, *Estimation with
Applications to Tracking and Navigation*, sec. 5.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_triangular
from scipy.stats import chi2

DEFAULT_BAND_PROBABILITY = 0.95
"""Probability of the two-sided chi-square band."""


def normalized_squared(errors, covariances) -> np.ndarray:
    """eᵀ P⁻¹ e for stacks of errors and covariances (NEES; NIS with innovations and S).

    Parameters
    ----------
    errors : array_like (..., d)
        Estimation errors x̂ − x (or innovations).
    covariances : array_like (..., d, d)
        The filter's covariances (or innovation covariances), broadcast against errors.

    Returns
    -------
    ndarray (...)
        The normalised squares [-].
    """
    e = np.asarray(errors, dtype=float)
    p = np.asarray(covariances, dtype=float)
    if e.ndim == 1 and p.ndim == 2:  # one pair (a filter's record): no broadcasting
        w = solve_triangular(np.linalg.cholesky(p), e, lower=True, check_finite=False)
        return np.float64(w @ w)
    d = e.shape[-1]
    batch = np.broadcast_shapes(e.shape[:-1], p.shape[:-2])
    chol = np.broadcast_to(np.linalg.cholesky(p), batch + (d, d))
    w = np.linalg.solve(chol, np.broadcast_to(e, batch + (d,))[..., None])[..., 0]
    return np.sum(w * w, axis=-1)


def chi2_band(dim, n_runs: int = 1, probability: float = DEFAULT_BAND_PROBABILITY):
    """Two-sided band of the mean of n_runs chi2(dim) values.

    Parameters
    ----------
    dim : int or array_like
        Degrees of freedom of one value (state or measurement dimension), per epoch.
    n_runs : int, default 1
        Number of independent runs averaged.
    probability : float, default DEFAULT_BAND_PROBABILITY
        Probability inside the band.

    Returns
    -------
    lower : float or ndarray
        chi2.ppf((1 - p)/2, N d) / N.
    upper : float or ndarray
        chi2.ppf((1 + p)/2, N d) / N.
    """
    dof = np.asarray(dim, dtype=float) * n_runs
    lower = chi2.ppf(0.5 * (1.0 - probability), dof) / n_runs
    upper = chi2.ppf(0.5 * (1.0 + probability), dof) / n_runs
    return lower, upper


@dataclass(frozen=True)
class ConsistencyResult:
    """Ensemble NEES or NIS per epoch against its chi-square band.

    Parameters
    ----------
    status : str
        "consistent" (the fraction in band reaches the required one) or "inconsistent".
    message : str
        The fraction and where the mean lies when it is out of band.
    mean : ndarray (T,)
        Ensemble mean per epoch [-].
    lower : ndarray (T,)
        Lower band edge per epoch.
    upper : ndarray (T,)
        Upper band edge per epoch.
    in_band : ndarray (T,) of bool
        Whether each epoch's mean lies in its band.
    fraction_in_band : float
        Fraction of epochs in band.
    n_runs : int
        Number of runs N.
    dim : ndarray (T,)
        Dimension per epoch.
    """

    status: str
    message: str
    mean: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    in_band: np.ndarray
    fraction_in_band: float
    n_runs: int
    dim: np.ndarray


def consistency_check(
    values, dim, probability=DEFAULT_BAND_PROBABILITY, required_fraction=0.9
) -> ConsistencyResult:
    """Compare per-epoch NEES or NIS of N runs with the band of their mean.

    Parameters
    ----------
    values : array_like (N, T) or (T,)
        NEES or NIS of each run (rows) at each epoch (columns); one row for one run.
    dim : int or array_like (T,)
        Dimension of the error or innovation per epoch.
    probability : float, default DEFAULT_BAND_PROBABILITY
        Probability of the band.
    required_fraction : float, default 0.9
        Fraction of epochs in band for the status "consistent".

    Returns
    -------
    ConsistencyResult
        Means, band, the epochs in band and the verdict.
    """
    v = np.atleast_2d(np.asarray(values, dtype=float))
    n_runs, n_epochs = v.shape
    d = np.broadcast_to(np.asarray(dim, dtype=float), (n_epochs,)).copy()
    mean = v.mean(axis=0)
    lower, upper = chi2_band(d, n_runs, probability)
    in_band = (mean >= lower) & (mean <= upper)
    fraction = float(np.mean(in_band)) if n_epochs else 0.0
    above, below = int(np.sum(mean > upper)), int(np.sum(mean < lower))
    status = "consistent" if fraction >= required_fraction else "inconsistent"
    message = (
        f"{fraction:.1%} of {n_epochs} epochs in the {probability:.0%} band of {n_runs} runs "
        f"({above} above, {below} below; required {required_fraction:.0%})"
    )
    return ConsistencyResult(status, message, mean, lower, upper, in_band, fraction, n_runs, d)


def record_nis(result):
    """NIS and dimension of every record of a filter run (edited ones included).

    Parameters
    ----------
    result : FilterResult
        A filter run.

    Returns
    -------
    nis : ndarray (T,)
        NIS per record [-].
    dim : ndarray (T,)
        Measurement dimension per record.
    """
    return (
        np.array([r.nis for r in result.records], dtype=float),
        np.array([r.dim for r in result.records], dtype=float),
    )
