"""Monte Carlo ensembles of a filter: one :class:`CaseRun` per member, statistics per epoch.

A member is one truth drawn from the a priori (and process noise, manoeuvre errors) with
the filter run on its measurements; :func:`case_run_from` keeps of the filter's records
what the ensemble needs: per epoch the error x̂ − x, the filter's covariance P and the
measurement's NIS. :func:`ensemble_stats` reduces N members on one time grid to, per
epoch, the mean error, the sample covariance of the errors about zero,

    Ĉ = (1/N) Σ eₖ eₖᵀ,   so that N Ĉᵢᵢ / Cᵢᵢ ~ chi2(N) for errors N(0, C),

the mean filter σ, and the ensemble mean NEES (dimension n) and NIS (the measurement's
dimension) against the chi-square band of N runs
(:func:`~relaysim.estimation.consistency.consistency_check`). Members whose status is not
"ok" (a filter that stopped, a member that raised) are left out of the statistics and
listed in the result, never dropped silently. Pure numpy: the runs themselves go
through :func:`relaysim.batch.montecarlo.run_monte_carlo`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .consistency import (
    DEFAULT_BAND_PROBABILITY,
    ConsistencyResult,
    consistency_check,
    normalized_squared,
)


@dataclass(frozen=True)
class CaseRun:
    """One Monte Carlo member: the filter's errors, covariances and NIS per epoch.

    Parameters
    ----------
    t_s : ndarray (T,)
        Epochs of the processed measurements [s].
    names : tuple of str
        State component names (n).
    error : ndarray (T, n)
        Estimate − truth after each measurement [state units].
    covariance : ndarray (T, n, n)
        The filter's covariance after each measurement.
    nis : ndarray (T,)
        NIS of each measurement [-] (an edited one's too: the gate's statistic).
    nis_dim : ndarray (T,)
        Dimension of each measurement.
    edited : ndarray (T,) of bool
        Whether the gate edited the measurement.
    status : str
        "ok", the filter's status when it stopped, or "error" when the member raised.
    message : str
        Why the status is not "ok" ("ok" otherwise).
    seed : int or None, default None
        The member's seed (set by the Monte Carlo driver).
    """

    t_s: np.ndarray
    names: tuple
    error: np.ndarray
    covariance: np.ndarray
    nis: np.ndarray
    nis_dim: np.ndarray
    edited: np.ndarray
    status: str
    message: str
    seed: int | None = None

    @property
    def nees(self) -> np.ndarray:
        """Normalised estimation error squared eᵀ P⁻¹ e per epoch, (T,).

        Returns
        -------
        ndarray (T,)
            NEES [-], chi2(n) for a consistent filter.
        """
        if self.error.shape[0] == 0:
            return np.empty(0)
        return normalized_squared(self.error, self.covariance)


def failed_run(seed: int | None, message: str, names=()) -> CaseRun:
    """The record of a member that produced nothing (it raised, its process died).

    Parameters
    ----------
    seed : int or None
        The member's seed.
    message : str
        What went wrong, on one line.
    names : sequence of str, default ()
        State names, when known.

    Returns
    -------
    CaseRun
        Empty arrays, status "error".
    """
    n = len(names)
    return CaseRun(
        t_s=np.empty(0),
        names=tuple(names),
        error=np.empty((0, n)),
        covariance=np.empty((0, n, n)),
        nis=np.empty(0),
        nis_dim=np.empty(0),
        edited=np.empty(0, dtype=bool),
        status="error",
        message=message,
        seed=seed,
    )


def case_run_from(result, truth_at, names) -> CaseRun:
    """A member from a filter run and its truth.

    Parameters
    ----------
    result : FilterResult
        The filter's run; its records must hold covariances (``store_covariance=True``).
    truth_at : callable
        ``truth_at(t_s) -> x_true (n,)`` at each record's epoch.
    names : sequence of str
        State component names (n), e.g. ``layout.names``.

    Returns
    -------
    CaseRun
        Errors, covariances and NIS per record; the filter's status and message.

    Raises
    ------
    ValueError
        If a record holds no covariance, or ``names`` or a truth has the wrong length.
    """
    names = tuple(names)
    n = len(names)
    records = result.records
    if any(r.covariance is None for r in records):
        raise ValueError("case_run_from: the records hold no covariance (store_covariance=False)")
    t = np.array([r.t_s for r in records], dtype=float)
    truth = np.array([np.asarray(truth_at(r.t_s), dtype=float) for r in records]).reshape(-1, n)
    x = np.array([r.x for r in records], dtype=float).reshape(-1, n)
    if truth.shape != x.shape:
        raise ValueError(
            f"case_run_from: {n} names {names} but states of length {x.shape[-1]} "
            f"and truths of shape {truth.shape}"
        )
    return CaseRun(
        t_s=t,
        names=names,
        error=x - truth,
        covariance=np.array([r.covariance for r in records], dtype=float).reshape(-1, n, n),
        nis=np.array([r.nis for r in records], dtype=float),
        nis_dim=np.array([r.dim for r in records], dtype=float),
        edited=np.array([r.edited for r in records], dtype=bool),
        status=result.status,
        message=result.message,
    )


@dataclass(frozen=True)
class EnsembleStats:
    """Statistics of N members per epoch, and the members left out.

    Parameters
    ----------
    status : str
        "ok" when every member was used, "partial" when some were left out.
    message : str
        Members used and left out, and the NEES and NIS verdicts.
    t_s : ndarray (T,)
        The common epochs [s].
    names : tuple of str
        State component names (n).
    n_runs : int
        Members used, N.
    n_members : int
        Members given.
    left_out : tuple of (int, int or None, str, str)
        (index, seed, status, message) of each member not used.
    mean_error : ndarray (T, n)
        Ensemble mean error [state units].
    sample_covariance : ndarray (T, n, n)
        (1/N) Σ e eᵀ, about zero [state units²].
    mean_sigma : ndarray (T, n)
        Mean of the filter's sqrt(diag P) [state units].
    nees : ConsistencyResult
        Ensemble mean NEES (dimension n) against its band.
    nis : ConsistencyResult
        Ensemble mean NIS (the measurement's dimension) against its band.
    n_edited : ndarray (T,) of int
        Members whose measurement was edited, per epoch.
    """

    status: str
    message: str
    t_s: np.ndarray
    names: tuple
    n_runs: int
    n_members: int
    left_out: tuple
    mean_error: np.ndarray
    sample_covariance: np.ndarray
    mean_sigma: np.ndarray
    nees: ConsistencyResult
    nis: ConsistencyResult
    n_edited: np.ndarray

    @property
    def sample_sigma(self) -> np.ndarray:
        """RMS error per epoch and state, sqrt(diag Ĉ), (T, n).

        Returns
        -------
        ndarray (T, n)
            [state units].
        """
        return np.sqrt(np.diagonal(self.sample_covariance, axis1=1, axis2=2))


def ensemble_stats(
    runs, probability: float = DEFAULT_BAND_PROBABILITY, required_fraction: float = 0.9
) -> EnsembleStats:
    """Per-epoch statistics of the members whose status is "ok".

    Parameters
    ----------
    runs : sequence of CaseRun
        The members (e.g. :attr:`relaysim.batch.montecarlo.MonteCarloResult.runs`).
    probability : float, default DEFAULT_BAND_PROBABILITY
        Probability of the NEES and NIS bands.
    required_fraction : float, default 0.9
        Fraction of epochs in band for a "consistent" NEES or NIS.

    Returns
    -------
    EnsembleStats
        Means, sample covariance, NEES and NIS against their bands of N runs.

    Raises
    ------
    ValueError
        If no member is "ok", or a member's epochs, names or measurement dimensions
        differ from the first used member's (the message names both).
    """
    runs = list(runs)
    used = [(i, r) for i, r in enumerate(runs) if r.status == "ok"]
    left = tuple((i, r.seed, r.status, r.message) for i, r in enumerate(runs) if r.status != "ok")
    if not used:
        raise ValueError(f"no member of {len(runs)} has status 'ok': {_describe(left)}")
    i0, first = used[0]
    for i, r in used[1:]:
        problem = _grid_problem(first, r)
        if problem:
            raise ValueError(
                f"member {i} (seed {r.seed}) does not match member {i0} (seed {first.seed}): "
                f"{problem}"
            )
    error = np.stack([r.error for _, r in used])
    cov = np.stack([r.covariance for _, r in used])
    n_runs = len(used)
    nees = consistency_check(
        np.stack([r.nees for _, r in used]), len(first.names), probability, required_fraction
    )
    nis = consistency_check(
        np.stack([r.nis for _, r in used]), first.nis_dim, probability, required_fraction
    )
    message = (
        f"{n_runs} of {len(runs)} members used"
        + (f"; left out: {_describe(left)}" if left else "")
        + f"; NEES {nees.status}: {nees.message}; NIS {nis.status}: {nis.message}"
    )
    return EnsembleStats(
        status="partial" if left else "ok",
        message=message,
        t_s=first.t_s.copy(),
        names=first.names,
        n_runs=n_runs,
        n_members=len(runs),
        left_out=left,
        mean_error=error.mean(axis=0),
        sample_covariance=np.einsum("kti,ktj->tij", error, error) / n_runs,
        mean_sigma=np.sqrt(np.diagonal(cov, axis1=2, axis2=3)).mean(axis=0),
        nees=nees,
        nis=nis,
        n_edited=np.sum([r.edited for _, r in used], axis=0).astype(int),
    )


def _grid_problem(first: CaseRun, run: CaseRun) -> str:
    if run.names != first.names:
        return f"state names {run.names}, not {first.names}"
    if run.t_s.shape != first.t_s.shape:
        return f"{run.t_s.shape[0]} epochs, not {first.t_s.shape[0]} (another time grid)"
    if not np.array_equal(run.t_s, first.t_s):
        k = int(np.argmax(run.t_s != first.t_s))
        return f"epoch {k} is t = {run.t_s[k]} s, not {first.t_s[k]} s (another time grid)"
    if not np.array_equal(run.nis_dim, first.nis_dim):
        k = int(np.argmax(run.nis_dim != first.nis_dim))
        return f"measurement dimension {run.nis_dim[k]:g} at epoch {k}, not {first.nis_dim[k]:g}"
    return ""


def _describe(left) -> str:
    return "; ".join(f"member {i} (seed {seed}) {status}: {msg}" for i, seed, status, msg in left)
