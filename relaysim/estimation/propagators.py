"""Two reference propagators for the filters: two-body motion and a linear system.

Both implement :class:`relaysim.estimation.models.Propagator`. The force-model
propagators of :mod:`relaysim.physics` plug into the filters the same way; these two
are small, independent and exact enough to test the filters against references.

- :class:`KeplerPropagator`: r'' = -μ r / |r|^3 in an inertial frame, the state
  [r (m), v (m/s), p...] with μ [m^3/s^2] either fixed or one of the parameters (every
  other parameter is constant). ``propagate`` integrates the state with the
  variational equations Φ' = A(x) Φ (DOP853); ``propagate_points`` integrates all the
  points as one ODE whose right-hand side is evaluated on every point at once.
- :class:`LinearPropagator`: x' = F x, so x1 = Φ x0 with Φ = expm(F dt), exact.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm


class KeplerPropagator:
    """Two-body motion about a point mass; μ fixed or estimated.

    Parameters
    ----------
    n : int
        State length (>= 6; components beyond the sixth are constant parameters).
    mu_m3_s2 : float, optional
        Fixed gravitational parameter [m^3/s^2]; required when ``mu_index`` is None.
    mu_index : int, optional
        Index of μ in the state (>= 6) when μ is estimated.
    rtol : float, default 1e-12
        Relative tolerance of the integration.
    """

    def __init__(self, n=6, mu_m3_s2=None, mu_index=None, rtol=1e-12):
        if n < 6:
            raise ValueError(f"KeplerPropagator: n must be >= 6, got {n}")
        if mu_index is None and mu_m3_s2 is None:
            raise ValueError("KeplerPropagator: give mu_m3_s2 or mu_index")
        if mu_index is not None and not 6 <= mu_index < n:
            raise ValueError(f"KeplerPropagator: mu_index must be in [6, {n}), got {mu_index}")
        self.n = int(n)
        self.mu_m3_s2 = None if mu_m3_s2 is None else float(mu_m3_s2)
        self.mu_index = mu_index
        self.rtol = float(rtol)
        self.nfev = 0

    def _mu(self, states):
        if self.mu_index is None:
            return np.full(states.shape[0], self.mu_m3_s2)
        return states[:, self.mu_index]

    def _derivative(self, states):
        """dX/dt for states (k, n)."""
        r = states[:, :3]
        r3 = np.linalg.norm(r, axis=1) ** 3
        out = np.zeros_like(states)
        out[:, :3] = states[:, 3:6]
        out[:, 3:6] = -(self._mu(states) / r3)[:, None] * r
        return out

    def _atol(self, x):
        r_scale = max(np.linalg.norm(x[:3]), 1.0)
        v_scale = max(np.linalg.norm(x[3:6]), 1e-3)
        p_scale = np.maximum(np.abs(x[6:]), 1e-3)
        return self.rtol * np.concatenate([[r_scale] * 3, [v_scale] * 3, p_scale])

    def state_matrix(self, x: np.ndarray) -> np.ndarray:
        """A = ∂f/∂x of the two-body dynamics at one state.

        Parameters
        ----------
        x : ndarray (n,)
            State [r m, v m/s, p].

        Returns
        -------
        ndarray (n, n)
            A: I in the ∂r'/∂v block, the gravity gradient in ∂v'/∂r, -r/|r|^3 in
            ∂v'/∂μ when μ is estimated, zeros elsewhere.
        """
        r = x[:3]
        rn = np.linalg.norm(r)
        mu = self._mu(x[None, :])[0]
        a = np.zeros((self.n, self.n))
        a[:3, 3:6] = np.eye(3)
        a[3:6, :3] = mu * (3.0 * np.outer(r, r) / rn**5 - np.eye(3) / rn**3)
        if self.mu_index is not None:
            a[3:6, self.mu_index] = -r / rn**3
        return a

    def propagate(self, t0_s: float, t1_s: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State and state-transition matrix from t0 to t1 (variational equations).

        Parameters
        ----------
        t0_s : float
            Start epoch [s].
        t1_s : float
            End epoch [s].
        x : ndarray (n,)
            State at t0, inertial frame.

        Returns
        -------
        x1 : ndarray (n,)
            State at t1.
        phi : ndarray (n, n)
            Φ(t1, t0).
        """
        x = np.asarray(x, dtype=float)
        n = self.n
        if t1_s == t0_s:
            return x.copy(), np.eye(n)

        def rhs(t, y):
            state = y[:n]
            phi = y[n:].reshape(n, n)
            return np.concatenate(
                [self._derivative(state[None, :])[0], (self.state_matrix(state) @ phi).ravel()]
            )

        y0 = np.concatenate([x, np.eye(n).ravel()])
        atol = np.concatenate([self._atol(x), np.full(n * n, self.rtol * 1e-6)])
        sol = self._solve(rhs, t0_s, t1_s, y0, atol)
        return sol[:n], sol[n:].reshape(n, n)

    def propagate_points(self, t0_s: float, t1_s: float, points: np.ndarray) -> np.ndarray:
        """Many states from t0 to t1 as one ODE (the right-hand side on all at once).

        Parameters
        ----------
        t0_s : float
            Start epoch [s].
        t1_s : float
            End epoch [s].
        points : ndarray (k, n)
            States at t0, inertial frame.

        Returns
        -------
        ndarray (k, n)
            States at t1.
        """
        pts = np.asarray(points, dtype=float)
        k, n = pts.shape
        if t1_s == t0_s:
            return pts.copy()

        def rhs(t, y):
            return self._derivative(y.reshape(k, n)).ravel()

        atol = np.tile(self._atol(pts.mean(axis=0)), k)
        return self._solve(rhs, t0_s, t1_s, pts.ravel(), atol).reshape(k, n)

    def _solve(self, rhs, t0_s, t1_s, y0, atol):
        sol = solve_ivp(rhs, (t0_s, t1_s), y0, method="DOP853", rtol=self.rtol, atol=atol,
                        t_eval=[t1_s], first_step=abs(t1_s - t0_s) or None)  # fmt: skip
        self.nfev += sol.nfev
        if sol.status != 0:
            raise RuntimeError(f"KeplerPropagator: {t0_s} -> {t1_s} s failed: {sol.message}")
        return sol.y[:, -1]


class LinearPropagator:
    """x' = F x: x1 = expm(F dt) x0, exact (Φ cached per dt).

    Parameters
    ----------
    f : array_like (n, n)
        The system matrix F [1/s].
    """

    def __init__(self, f):
        self.f = np.asarray(f, dtype=float)
        if self.f.ndim != 2 or self.f.shape[0] != self.f.shape[1]:
            raise ValueError(f"LinearPropagator: F must be square, got shape {self.f.shape}")
        self.n = self.f.shape[0]
        self._cache = {}

    def transition(self, dt_s: float) -> np.ndarray:
        """Φ(dt) = expm(F dt).

        Parameters
        ----------
        dt_s : float
            Step length [s].

        Returns
        -------
        ndarray (n, n)
            The state-transition matrix.
        """
        key = float(dt_s)
        if key not in self._cache:
            self._cache[key] = expm(self.f * key)
        return self._cache[key]

    def propagate(self, t0_s: float, t1_s: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x1 = Φ x0 and Φ.

        Parameters
        ----------
        t0_s : float
            Start epoch [s].
        t1_s : float
            End epoch [s].
        x : ndarray (n,)
            State at t0.

        Returns
        -------
        x1 : ndarray (n,)
            State at t1.
        phi : ndarray (n, n)
            Φ(t1, t0).
        """
        phi = self.transition(t1_s - t0_s)
        return phi @ np.asarray(x, dtype=float), phi.copy()

    def propagate_points(self, t0_s: float, t1_s: float, points: np.ndarray) -> np.ndarray:
        """X1 = X0 Φᵀ.

        Parameters
        ----------
        t0_s : float
            Start epoch [s].
        t1_s : float
            End epoch [s].
        points : ndarray (k, n)
            States at t0.

        Returns
        -------
        ndarray (k, n)
            States at t1.
        """
        return np.asarray(points, dtype=float) @ self.transition(t1_s - t0_s).T


def constant_velocity_matrix(n: int = 6) -> np.ndarray:
    """F of the double integrator r' = v, v' = 0 (parameters constant), (n, n).

    Parameters
    ----------
    n : int, default 6
        State length (>= 6).

    Returns
    -------
    ndarray (n, n)
        F with I in the ∂r'/∂v block.
    """
    f = np.zeros((n, n))
    f[:3, 3:6] = np.eye(3)
    return f
