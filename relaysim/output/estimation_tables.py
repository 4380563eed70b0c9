"""Sequential-estimation results as tables: filter runs, residuals, LinCov, ensembles.

Each function turns one result object of :mod:`relaysim.estimation` into a pandas
DataFrame (written as CSV by the caller). State columns take the layout's component
names ("x", "vx", "mu", "C_2_0", ...), in the state's own SI units (m, m/s, m^3/s^2, -);
mixed-unit columns (a residual, a per-state variance in the long LinCov table) are in
the unit of their measurement or state.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from relaysim.estimation.consistency import normalized_squared
from relaysim.estimation.lincov import PARTITIONS

RESIDUAL_COLUMNS = [
    "t_s", "measurement", "component", "innovation", "normalized", "nis", "dim", "edited",
]  # fmt: skip
"""Columns of :func:`residuals_frame`."""

LINCOV_SOURCES = (*PARTITIONS, "true", "formal")
"""Covariances of :func:`lincov_frame`: the partitions, their sum's own recursion, the
filter's."""


def filter_frame(result, layout, truth_at=None) -> pd.DataFrame:
    """One row per record of a filter run: estimate, sigma, error and consistency.

    Parameters
    ----------
    result : FilterResult
        A filter run (:meth:`relaysim.estimation.kalman.SequentialFilter.run`).
    layout : StateLayout
        Names and position / velocity slices of the state.
    truth_at : callable, optional
        ``truth_at(t_s) -> x_true (n,)``; adds the error columns and NEES.

    Returns
    -------
    pandas.DataFrame
        t_s, measurement; per state name ``<name>`` (the estimate) and ``<name>_sigma``
        (sqrt of diag P); with a truth ``<name>_error`` (estimate − truth),
        position_error_m, velocity_error_m_s (norms) and nees (NaN when the records hold
        no covariance); position_sigma_m and velocity_sigma_m_s (sqrt of the trace of
        the block); nis, nis_dim, edited, recovery.
    """
    names, records = layout.names, result.records
    n = layout.n
    x = np.array([r.x for r in records], dtype=float).reshape(-1, n)
    sigma = np.array([r.sigma for r in records], dtype=float).reshape(-1, n)
    cols = {
        "t_s": np.array([r.t_s for r in records], dtype=float),
        "measurement": [r.measurement for r in records],
    }
    for i, name in enumerate(names):
        cols[name] = x[:, i]
        cols[f"{name}_sigma"] = sigma[:, i]
    if truth_at is not None:
        truth = np.array([np.asarray(truth_at(r.t_s), dtype=float) for r in records])
        error = x - truth.reshape(-1, n)
        for i, name in enumerate(names):
            cols[f"{name}_error"] = error[:, i]
        cols["position_error_m"] = np.linalg.norm(error[:, layout.position], axis=1)
        cols["velocity_error_m_s"] = np.linalg.norm(error[:, layout.velocity], axis=1)
        nees = np.full(len(records), np.nan)
        if records and all(r.covariance is not None for r in records):
            nees = normalized_squared(error, np.array([r.covariance for r in records]))
        cols["nees"] = nees
    cols["position_sigma_m"] = np.sqrt(np.sum(sigma[:, layout.position] ** 2, axis=1))
    cols["velocity_sigma_m_s"] = np.sqrt(np.sum(sigma[:, layout.velocity] ** 2, axis=1))
    cols["nis"] = np.array([r.nis for r in records], dtype=float)
    cols["nis_dim"] = np.array([r.dim for r in records], dtype=int)
    cols["edited"] = np.array([r.edited for r in records], dtype=bool)
    cols["recovery"] = [r.recovery for r in records]
    return pd.DataFrame(cols)


def residuals_frame(result) -> pd.DataFrame:
    """One row per component of each measurement's innovation.

    The records hold the innovation y and its NIS yᵀ S⁻¹ y but not S, so the normalised
    residual y / sqrt(S) is known exactly for a scalar measurement only
    (sign(y) sqrt(NIS)); for a vector measurement it is NaN.

    Parameters
    ----------
    result : FilterResult
        A filter run.

    Returns
    -------
    pandas.DataFrame
        :data:`RESIDUAL_COLUMNS`: epoch [s], model name, component index, innovation
        z − h(x⁻) [the measurement's unit], normalised innovation [-] (scalar
        measurements), the record's NIS and dimension, and whether it was edited.
    """
    rows = []
    for r in result.records:
        y = np.asarray(r.innovation, dtype=float).reshape(-1)
        norm = float(np.sign(y[0]) * np.sqrt(r.nis)) if y.shape[0] == 1 else np.nan
        for j, value in enumerate(y):
            rows.append((r.t_s, r.measurement, j, value, norm, r.nis, r.dim, r.edited))
    return pd.DataFrame(rows, columns=RESIDUAL_COLUMNS)


def lincov_frame(lincov_result, names, t_s=None) -> pd.DataFrame:
    """One row per epoch and state: the variance and sigma of each LinCov source.

    Parameters
    ----------
    lincov_result : LinCovResult
        From :func:`relaysim.estimation.lincov.linear_covariance`.
    names : sequence of str
        State component names (n), e.g. ``layout.names``.
    t_s : array_like (N,), optional
        Epochs for the t_s column [s] (e.g. from another origin); default the result's.

    Returns
    -------
    pandas.DataFrame
        t_s, state, then ``variance_<source>`` and ``sigma_<source>`` for each source of
        :data:`LINCOV_SOURCES` [the state's unit² and unit]; the partitions' variances
        sum to variance_true; a sigma is sqrt of the variance clipped at 0 (a partition
        may be −1e-16 by round-off).

    Raises
    ------
    ValueError
        If ``names`` or ``t_s`` does not match the result's shape.
    """
    names = tuple(names)
    n_epochs, n = lincov_result.true.shape[:2]
    t = lincov_result.t_s if t_s is None else np.asarray(t_s, dtype=float)
    if len(names) != n or t.shape != (n_epochs,):
        raise ValueError(
            f"lincov_frame: the result has {n_epochs} epochs of {n} states; got "
            f"{len(names)} names and t_s of shape {t.shape}"
        )
    covs = {**lincov_result.partitions, "true": lincov_result.true, "formal": lincov_result.formal}
    cols = {"t_s": np.repeat(t, n), "state": np.tile(np.array(names, dtype=object), n_epochs)}
    for source in LINCOV_SOURCES:
        cols[f"variance_{source}"] = np.diagonal(covs[source], axis1=1, axis2=2).reshape(-1)
    for source in LINCOV_SOURCES:
        cols[f"sigma_{source}"] = np.sqrt(np.clip(cols[f"variance_{source}"], 0.0, None))
    return pd.DataFrame(cols)


def ensemble_frame(stats) -> pd.DataFrame:
    """One row per epoch of a Monte Carlo ensemble: NEES, NIS and their bands, errors.

    Parameters
    ----------
    stats : EnsembleStats
        From :func:`relaysim.estimation.ensemble.ensemble_stats`.

    Returns
    -------
    pandas.DataFrame
        t_s, n_runs; nees_mean, nees_lower, nees_upper, nees_in_band; nis_mean, nis_lower,
        nis_upper, nis_in_band, nis_dim, n_edited; per state ``<name>_mean_error``,
        ``<name>_sample_sigma`` (RMS error) and ``<name>_filter_sigma`` (mean filter
        sigma) [state units].
    """
    cols = {"t_s": stats.t_s, "n_runs": np.full(stats.t_s.shape, stats.n_runs)}
    for label, check in (("nees", stats.nees), ("nis", stats.nis)):
        cols[f"{label}_mean"] = check.mean
        cols[f"{label}_lower"] = check.lower
        cols[f"{label}_upper"] = check.upper
        cols[f"{label}_in_band"] = check.in_band
    cols["nis_dim"] = stats.nis.dim.astype(int)
    cols["n_edited"] = stats.n_edited
    sample = stats.sample_sigma
    for i, name in enumerate(stats.names):
        cols[f"{name}_mean_error"] = stats.mean_error[:, i]
        cols[f"{name}_sample_sigma"] = sample[:, i]
        cols[f"{name}_filter_sigma"] = stats.mean_sigma[:, i]
    return pd.DataFrame(cols)


__all__ = [
    "LINCOV_SOURCES",
    "RESIDUAL_COLUMNS",
    "ensemble_frame",
    "filter_frame",
    "lincov_frame",
    "residuals_frame",
]
