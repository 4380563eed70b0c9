"""Unscented Kalman filter with scaled (van der Merwe) sigma points.

For a state of length L, λ = α²(L + κ) − L and the 2L + 1 sigma points are
X₀ = x, X_i = x + √(L + λ) Sᵢ, X_{L+i} = x − √(L + λ) Sᵢ (Sᵢ the i-th column of the
lower Cholesky factor of P), with weights W₀ᵐ = λ / (L + λ), W₀ᶜ = W₀ᵐ + 1 − α² + β,
Wᵢ = 1 / (2(L + λ)). Seed 002 (eqs. 22-37) with three corrections (design.md):

1. the sigma points are redrawn from the predicted mean and covariance before the
   measurement step (as filterpy's ``UnscentedKalmanFilter`` does at the end of
   ``predict``), so Q(Δt) — added after the unscented transform — reaches the
   measurement's cross-covariance;
2. safe defaults α = 1, β = 2, κ = 0 (λ = 0, W₀ᵐ = 0, W₀ᶜ = 2). Seed 002's α ~ 1e-3
   with L ≈ 83 gives W₀ ≈ −10⁶: accepted, but warned about (``warnings.warn`` and the
   filter's ``warnings``, carried into the result) whenever W₀ < 0;
3. every Cholesky factorisation checks positive definiteness and mends the covariance
   when needed (:func:`relaysim.estimation.covariance.checked_cholesky`), the record
   saying so.

All sigma points are propagated in one ``propagate_points`` call. The update is
K = Pxz S⁻¹, x⁺ = x⁻ + K y, P⁺ = P⁻ − K S Kᵀ (symmetrised).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .covariance import DEFAULT_GATE_PROBABILITY, checked_cholesky
from .kalman import SequentialFilter


def merwe_weights(n: int, alpha: float = 1.0, beta: float = 2.0, kappa: float = 0.0):
    """Weights of the scaled sigma points for a state of length n.

    Parameters
    ----------
    n : int
        State length L.
    alpha : float, default 1.0
        Spread of the points, > 0.
    beta : float, default 2.0
        Prior-distribution term (2 for a Gaussian).
    kappa : float, default 0.0
        Secondary scaling; n + λ must stay > 0.

    Returns
    -------
    wm : ndarray (2n + 1,)
        Mean weights (sum to 1).
    wc : ndarray (2n + 1,)
        Covariance weights.
    lam : float
        λ = α²(n + κ) − n.
    """
    if not alpha > 0.0:
        raise ValueError(f"merwe_weights: alpha must be > 0, got {alpha}")
    lam = alpha**2 * (n + kappa) - n
    if not n + lam > 0.0:
        raise ValueError(f"merwe_weights: n + lambda = {n + lam} must be > 0 (kappa {kappa})")
    wm = np.full(2 * n + 1, 0.5 / (n + lam))
    wc = wm.copy()
    wm[0] = lam / (n + lam)
    wc[0] = lam / (n + lam) + 1.0 - alpha**2 + beta
    return wm, wc, lam


def sigma_points(x: np.ndarray, chol: np.ndarray, lam: float) -> np.ndarray:
    """The 2n + 1 scaled sigma points from a mean and a lower Cholesky factor.

    Parameters
    ----------
    x : ndarray (n,)
        Mean.
    chol : ndarray (n, n)
        Lower factor L of P (L Lᵀ = P).
    lam : float
        λ of :func:`merwe_weights`.

    Returns
    -------
    ndarray (2n + 1, n)
        x, x + √(n + λ) L[:, i] (i = 0..n−1), x − √(n + λ) L[:, i].
    """
    n = x.shape[0]
    spread = math.sqrt(n + lam) * chol.T
    return np.concatenate([x[None, :], x + spread, x - spread])


def unscented_transform(points: np.ndarray, wm: np.ndarray, wc: np.ndarray):
    """Weighted mean and covariance of transformed sigma points.

    Parameters
    ----------
    points : ndarray (2n + 1, d)
        Transformed points.
    wm : ndarray (2n + 1,)
        Mean weights.
    wc : ndarray (2n + 1,)
        Covariance weights.

    Returns
    -------
    mean : ndarray (d,)
        Σ Wᵐᵢ Yᵢ.
    covariance : ndarray (d, d)
        Σ Wᶜᵢ (Yᵢ − mean)(Yᵢ − mean)ᵀ (no noise added).
    """
    mean = wm @ points
    d = points - mean
    return mean, (d.T * wc) @ d


class UnscentedKalmanFilter(SequentialFilter):
    """UKF with scaled sigma points, redrawn after the prediction, and a PD recovery.

    Parameters
    ----------
    propagator : Propagator
        Dynamics; ``propagate_points`` moves all sigma points in one call.
    process_noise : callable, optional
        dt_s -> Q (n, n), added after the unscented transform; None adds none.
    gate_probability : float or None, default DEFAULT_GATE_PROBABILITY
        Chi-square probability of the innovation gate; None disables it.
    recovery : str, default "floor"
        Positive-definiteness recovery (:data:`relaysim.estimation.covariance.RECOVERIES`).
    store_covariance : bool, default True
        Keep the full P in every record.
    alpha : float, default 1.0
        Sigma-point spread.
    beta : float, default 2.0
        Prior-distribution term.
    kappa : float, default 0.0
        Secondary scaling.
    """

    name = "ukf"

    def __init__(
        self,
        propagator,
        process_noise=None,
        gate_probability=DEFAULT_GATE_PROBABILITY,
        recovery="floor",
        store_covariance=True,
        alpha=1.0,
        beta=2.0,
        kappa=0.0,
    ):
        super().__init__(propagator, process_noise, gate_probability, recovery, store_covariance)
        self.alpha, self.beta, self.kappa = float(alpha), float(beta), float(kappa)

    def reset(self, t0_s: float, x0: np.ndarray, p0: np.ndarray) -> None:
        """Start from an a priori; compute the weights and warn when W₀ < 0.

        Parameters
        ----------
        t0_s : float
            Epoch of the a priori [s].
        x0 : array_like (n,)
            A-priori mean.
        p0 : array_like (n, n)
            A-priori covariance, positive definite.
        """
        super().reset(t0_s, x0, p0)
        n = self.x.shape[0]
        self.wm, self.wc, self.lam = merwe_weights(n, self.alpha, self.beta, self.kappa)
        self.warnings = ()
        if self.wm[0] < 0.0:
            text = (
                f"ukf: W0 = {self.wm[0]:.4g} < 0 (alpha = {self.alpha:g}, L = {n}): the "
                "unscented covariance may lose positive definiteness; alpha = 1, beta = 2, "
                "kappa = 0 are safe"
            )
            warnings.warn(text, RuntimeWarning, stacklevel=2)
            self.warnings = (text,)

    def _draw(self, t_s):
        chol, p, note = checked_cholesky(self.P, self.recovery, t_s)
        if note:
            self.P = p
            self._notes.append(note)
        return sigma_points(self.x, chol, self.lam)

    def _predict_impl(self, t0_s, t1_s):
        moved = self.propagator.propagate_points(t0_s, t1_s, self._draw(t0_s))
        return unscented_transform(moved, self.wm, self.wc)

    def _innovation_impl(self, t_s, z, model):
        points = self._draw(t_s)
        zs = np.asarray(model.predict(t_s, points), dtype=float)
        zhat = self.wm @ zs
        dz = np.asarray(model.residual(zs, zhat), dtype=float)
        s = (dz.T * self.wc) @ dz + np.asarray(model.noise_covariance(), dtype=float)
        pxz = ((points - self.x).T * self.wc) @ dz
        y = np.asarray(model.residual(z, zhat), dtype=float)
        return y, s, pxz

    def _update_impl(self, t_s, y, s, model, context):
        k = np.linalg.solve(s, context.T).T
        return self.x + k @ y, self.P - k @ s @ k.T
