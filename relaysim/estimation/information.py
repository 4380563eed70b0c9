"""Batch weighted least squares with an a priori, and the Cramér-Rao bound.

The batch estimates the state at an epoch t0 from all observations at once. Linearised
about a reference x_ref(t0), with Φ(t_k, t0) from the propagator, Hₖ = ∂h/∂x(x_ref(t_k))
Φ(t_k, t0) and the residual yₖ = zₖ ⊖ h(x_ref(t_k)), both whitened by R = L Lᵀ, the
information form with the a priori (x̄, P̄) is

    Λ = P̄⁻¹ + Σ Hₖᵀ Rₖ⁻¹ Hₖ,    N = P̄⁻¹ (x̄ − x_ref) + Σ Hₖᵀ Rₖ⁻¹ yₖ,
    x_ref ← x_ref + Λ⁻¹ N,

iterated (Gauss-Newton) until the correction is below ``tolerance`` times the
estimate's sigma; P = Λ⁻¹. On a linear-Gaussian problem this is the exact posterior,
so it equals a Kalman filter's result mapped to t0 (or, mapped forward, the filter's
final estimate).

The Cramér-Rao bound of the data alone is J⁻¹ with J = Σ HᵀR⁻¹H (the Fisher
information); with the a priori, (P̄⁻¹ + J)⁻¹. :func:`cramer_rao_bound` reports J's
rank and condition number after scaling to unit diagonal (so units do not matter) and
names the states the data leave unobservable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .covariance import symmetrize, whiten

RANK_TOLERANCE = 1e-10
"""Eigenvalues of the unit-diagonal information below this fraction of the largest are
treated as zero (unobservable directions)."""


@dataclass(frozen=True)
class BatchResult:
    """A batch least-squares estimate at the reference epoch.

    Parameters
    ----------
    status : str
        "ok" or "not-converged".
    message : str
        Why the status is not "ok" ("ok" otherwise).
    t0_s : float
        Epoch of the estimate [s].
    x : ndarray (n,)
        Estimate at t0.
    covariance : ndarray (n, n)
        Λ⁻¹.
    information : ndarray (n, n)
        Λ = P̄⁻¹ + J at the final reference.
    data_information : ndarray (n, n)
        J = Σ HᵀR⁻¹H, the data alone.
    iterations : int
        Gauss-Newton iterations made.
    residual_rms : float
        RMS of the whitened residuals at the final reference [-] (≈ 1 when R is right).
    """

    status: str
    message: str
    t0_s: float
    x: np.ndarray
    covariance: np.ndarray
    information: np.ndarray
    data_information: np.ndarray
    iterations: int
    residual_rms: float


def accumulate_information(t0_s: float, x_ref: np.ndarray, observations, propagator):
    """J = Σ HᵀR⁻¹H and Σ HᵀR⁻¹y along the reference trajectory from x_ref(t0).

    Parameters
    ----------
    t0_s : float
        Reference epoch [s], not after the first observation.
    x_ref : ndarray (n,)
        Reference state at t0.
    observations : iterable of Observation
        In time order.
    propagator : Propagator
        Dynamics; ``propagate`` gives the state and Φ of each leg.

    Returns
    -------
    information : ndarray (n, n)
        J.
    normal : ndarray (n,)
        Σ HᵀR⁻¹y.
    chi2 : float
        Σ yᵀR⁻¹y (whitened residuals squared).
    count : int
        Number of scalar measurements.
    """
    x = np.asarray(x_ref, dtype=float)
    n = x.shape[0]
    phi_total = np.eye(n)
    info, normal = np.zeros((n, n)), np.zeros(n)
    chi2, count, t = 0.0, 0, float(t0_s)
    for obs in observations:
        if obs.t_s < t:
            raise ValueError(
                f"batch: measurement {obs.model.name!r} at t = {obs.t_s} s is out of time order"
            )
        x, phi = propagator.propagate(t, obs.t_s, x)
        phi_total = phi @ phi_total
        t = float(obs.t_s)
        model = obs.model
        y = model.residual(np.asarray(obs.z, dtype=float), model.predict(t, x))
        yw, hw = whiten(y, model.jacobian(t, x) @ phi_total, model.noise_covariance())
        info += hw.T @ hw
        normal += hw.T @ yw
        chi2 += float(yw @ yw)
        count += yw.shape[0]
    return symmetrize(info), normal, chi2, count


def batch_least_squares(
    t0_s, x_apriori, p_apriori, observations, propagator, max_iterations=10, tolerance=1e-10
) -> BatchResult:
    """Gauss-Newton batch fit with an a priori, in information form.

    Parameters
    ----------
    t0_s : float
        Epoch of the a priori and of the estimate [s].
    x_apriori : array_like (n,)
        A-priori mean x̄ (also the first reference).
    p_apriori : array_like (n, n)
        A-priori covariance P̄, positive definite.
    observations : sequence of Observation
        In time order, at or after t0.
    propagator : Propagator
        Dynamics.
    max_iterations : int, default 10
        Most Gauss-Newton iterations.
    tolerance : float, default 1e-10
        Convergence when every |Δxᵢ| < tolerance σᵢ.

    Returns
    -------
    BatchResult
        The estimate at t0, its covariance and information.
    """
    observations = list(observations)
    xbar = np.asarray(x_apriori, dtype=float)
    lam0 = np.linalg.inv(np.asarray(p_apriori, dtype=float))
    x_ref = xbar.copy()
    status, message = "not-converged", f"not converged in {max_iterations} iterations"
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        info, normal, chi2, count = accumulate_information(t0_s, x_ref, observations, propagator)
        lam = symmetrize(lam0 + info)
        chol = np.linalg.cholesky(lam)
        rhs = lam0 @ (xbar - x_ref) + normal
        dx = np.linalg.solve(chol.T, np.linalg.solve(chol, rhs))
        cov = symmetrize(np.linalg.inv(lam))
        x_ref = x_ref + dx
        if np.all(np.abs(dx) < tolerance * np.sqrt(np.diag(cov))):
            status, message = "ok", "ok"
            break
    info, _, chi2, count = accumulate_information(t0_s, x_ref, observations, propagator)
    lam = symmetrize(lam0 + info)
    return BatchResult(
        status=status,
        message=message,
        t0_s=float(t0_s),
        x=x_ref,
        covariance=symmetrize(np.linalg.inv(lam)),
        information=lam,
        data_information=info,
        iterations=iterations,
        residual_rms=float(np.sqrt(chi2 / max(count, 1))),
    )


@dataclass(frozen=True)
class CramerRaoResult:
    """The Cramér-Rao bound of an information matrix, with and without the a priori.

    Parameters
    ----------
    status : str
        "ok" (the data determine every state) or "rank-deficient".
    message : str
        Which states are unobservable, or "ok".
    covariance : ndarray (n, n)
        J⁻¹ of the data alone (a pseudo-inverse when rank-deficient).
    covariance_with_apriori : ndarray (n, n) or None
        (P̄⁻¹ + J)⁻¹, when an a priori was given.
    rank : int
        Rank of J (unit-diagonal form).
    condition : float
        Condition number of J's unit-diagonal form (inf when rank-deficient).
    unobservable : tuple of str
        Names of the states lying mostly (> 1/2 of their unit vector) in J's null space.
    """

    status: str
    message: str
    covariance: np.ndarray
    covariance_with_apriori: np.ndarray | None
    rank: int
    condition: float
    unobservable: tuple


def cramer_rao_bound(information, p_apriori=None, names=None, rank_tolerance=RANK_TOLERANCE):
    """Bound on the covariance of any unbiased estimator, and observability.

    Parameters
    ----------
    information : array_like (n, n)
        Fisher information of the data J = Σ HᵀR⁻¹H.
    p_apriori : array_like (n, n), optional
        A-priori covariance; adds the bound with the a priori.
    names : sequence of str, optional
        State names (defaults to "x0", "x1", ...).
    rank_tolerance : float, default RANK_TOLERANCE
        Relative eigenvalue threshold of the unit-diagonal J.

    Returns
    -------
    CramerRaoResult
        The bounds, rank, condition number and unobservable states.
    """
    j = symmetrize(np.asarray(information, dtype=float))
    n = j.shape[0]
    names = tuple(names) if names is not None else tuple(f"x{i}" for i in range(n))
    d = np.diag(j)
    scale = np.where(d > 0.0, 1.0 / np.sqrt(np.where(d > 0.0, d, 1.0)), 0.0)
    w, v = np.linalg.eigh(j * np.outer(scale, scale))
    null = w <= rank_tolerance * max(w[-1], 0.0)
    rank = int(n - np.count_nonzero(null))
    loading = np.sum(v[:, null] ** 2, axis=1)
    hidden = (loading > 0.5) | (d <= 0.0)
    unobservable = tuple(nm for nm, h in zip(names, hidden, strict=True) if h)
    with_apriori = None
    if p_apriori is not None:
        lam = j + np.linalg.inv(np.asarray(p_apriori, dtype=float))
        with_apriori = symmetrize(np.linalg.inv(lam))
    if rank == n:
        return CramerRaoResult(
            "ok", "ok", symmetrize(np.linalg.inv(j)), with_apriori, rank, float(w[-1] / w[0]), ()
        )
    message = f"information of rank {rank} < {n}; unobservable: {', '.join(unobservable) or '-'}"
    return CramerRaoResult(
        "rank-deficient", message, np.linalg.pinv(j), with_apriori, rank, np.inf, unobservable
    )
