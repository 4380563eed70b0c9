"""Extended Kalman filter: the state-transition matrix, Joseph updates, scalar sequences.

Prediction over [t0, t1]: x⁻ = φ(t1; t0, x), P⁻ = Φ P Φᵀ + Q(Δt) with Φ from the
propagator's variational equations (Q added by :class:`SequentialFilter`). The update
linearises h once at the prior, H = ∂h/∂x(x⁻), innovation y = z ⊖ h(x⁻) (the model's
residual, so angles wrap), S = H P⁻ Hᵀ + R, and the gate tests yᵀ S⁻¹ y. Then either

- ``sequential=True`` (default): the m components are processed as m scalar updates,
  after whitening with R = L Lᵀ (y ← L⁻¹ y, H ← L⁻¹ H, R ← I) when R is not diagonal,
  each with the residual taken about the running correction dx (yᵢ − Hᵢ dx), so that
  the sequence equals the vector update exactly for a linear h; or
- ``sequential=False``: one vector update with K = P⁻ Hᵀ S⁻¹.

Every covariance update is the Joseph form (I − KH) P (I − KH)ᵀ + K R Kᵀ, symmetrised.

With ``second_order=True``, a model that has a ``hessian`` (the relay range's
curvature, h_xx) is taken to second order, as the Gaussian second-order filter does: the
predicted measurement gains ½ tr(h_xx P) and R gains ½ tr(h_xx P h_xx P), the spread of
the curvature over the prior. A range 12 km long whose end is uncertain by 100 m bends
by |δ|² / 2ρ ≈ 0.4 m across the prior; the first-order EKF takes that bend for
information and becomes overconfident (tests/test_navigation_ensemble.py measures it).
"""

from __future__ import annotations

import numpy as np

from .covariance import DEFAULT_GATE_PROBABILITY, joseph_update, whiten
from .kalman import SequentialFilter

_ONE = np.ones((1, 1))


class ExtendedKalmanFilter(SequentialFilter):
    """EKF with Joseph-form, optionally scalar-sequential updates.

    Parameters
    ----------
    propagator : Propagator
        Dynamics; ``propagate`` gives the state and Φ.
    process_noise : callable, optional
        dt_s -> Q (n, n); None adds none.
    gate_probability : float or None, default DEFAULT_GATE_PROBABILITY
        Chi-square probability of the innovation gate; None disables it.
    recovery : str, default "floor"
        Positive-definiteness recovery (:data:`relaysim.estimation.covariance.RECOVERIES`).
    store_covariance : bool, default True
        Keep the full P in every record.
    sequential : bool, default True
        Scalar sequential updates (whitened); False for one vector update.
    iterations : int, default 1
        Linearisations of h per update: 1 is the EKF; more is the iterated EKF (Gauss-
        Newton on the update's cost: h relinearised at each new estimate, one vector
        update from the prior with the last H, stopping early when the step is below
        1e-9 of the state's sigma), for ranges far from linear over the prior's spread.
    second_order : bool, default False
        Add the second-order terms of models that have a ``hessian`` (see the module).

    Raises
    ------
    ValueError
        If ``iterations`` < 1.
    """

    name = "ekf"

    def __init__(
        self,
        propagator,
        process_noise=None,
        gate_probability=DEFAULT_GATE_PROBABILITY,
        recovery="floor",
        store_covariance=True,
        sequential=True,
        iterations=1,
        second_order=False,
    ):
        super().__init__(propagator, process_noise, gate_probability, recovery, store_covariance)
        self.sequential = bool(sequential)
        self.second_order = bool(second_order)
        if int(iterations) < 1:
            raise ValueError(f"ekf: iterations must be >= 1, got {iterations!r}")
        self.iterations = int(iterations)

    def _predict_impl(self, t0_s, t1_s):
        x1, phi = self.propagator.propagate(t0_s, t1_s, self.x)
        return x1, phi @ self.P @ phi.T

    def _innovation_impl(self, t_s, z, model):
        h = np.asarray(model.jacobian(t_s, self.x), dtype=float)
        r = np.asarray(model.noise_covariance(), dtype=float)
        y = np.asarray(model.residual(z, model.predict(t_s, self.x)), dtype=float)
        bias = None
        if self.second_order and hasattr(model, "hessian"):
            hp = np.asarray(model.hessian(t_s, self.x), dtype=float) @ self.P  # (m, n, n)
            bias = 0.5 * np.trace(hp, axis1=1, axis2=2)
            y = y - bias
            r = r + np.diag(0.5 * np.einsum("kij,kji->k", hp, hp))
        return y, h @ self.P @ h.T + r, (h, r, z, bias)

    def _update_impl(self, t_s, y, s, model, context):
        h, r, z, bias = context
        if self.iterations > 1:
            return self._iterated(t_s, z, model, h, r, bias)
        if not self.sequential:
            k = np.linalg.solve(s, h @ self.P).T
            return self.x + k @ y, joseph_update(self.P, k, h, r)
        yw, hw = whiten(y, h, r)
        dx = np.zeros_like(self.x)
        p = self.P
        for i in range(yw.shape[0]):
            hi = hw[i : i + 1]
            ph = p @ hi[0]
            k = (ph / (hi[0] @ ph + 1.0))[:, None]
            dx = dx + k[:, 0] * (yw[i] - hi[0] @ dx)
            p = joseph_update(p, k, hi, _ONE)
        return self.x + dx, p

    def _iterated(self, t_s, z, model, h, r, bias=None):
        """The iterated update: x_i+1 = x⁻ + K_i (z ⊖ h(x_i) − H_i (x⁻ − x_i)) (less the
        second-order bias of the prior, when there is one)."""
        prior, p = self.x, self.P
        x_i, h_i = prior, h
        floor = 1e-9 * np.sqrt(np.diag(p))
        for it in range(self.iterations):
            y_i = np.asarray(model.residual(z, model.predict(t_s, x_i)), dtype=float)
            y_i = y_i - h_i @ (prior - x_i) - (0.0 if bias is None else bias)
            k = np.linalg.solve(h_i @ p @ h_i.T + r, h_i @ p).T
            x_new = prior + k @ y_i
            if it == self.iterations - 1 or np.all(np.abs(x_new - x_i) <= floor):
                break
            x_i, h_i = x_new, np.asarray(model.jacobian(t_s, x_new), dtype=float)
        return x_new, joseph_update(p, k, h_i, r)
