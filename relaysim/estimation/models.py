"""What the sequential filters need from a measurement and from the dynamics.

Two written contracts (``typing.Protocol``), so that the filters stay generic:

- :class:`MeasurementModel`: z = h(t, x) + n, n ~ N(0, R). ``predict`` takes one state
  (n,) -> (m,) or many (k, n) -> (k, m) at once (the UKF passes all its sigma points in
  one call); ``jacobian`` is H = ∂h/∂x (m, n); ``residual(z, zhat)`` is z - zhat unless
  the model wraps angles; ``simulate`` makes a noisy observable from the truth.
- :class:`Propagator`: ``propagate(t0_s, t1_s, x)`` -> (x1, Φ(t1, t0)) for the EKF and
  ``propagate_points(t0_s, t1_s, X)`` -> X1 for the UKF, every point in one call.

:class:`MeasurementBase` keeps the bookkeeping (the default residual, the simulator from
R's Cholesky factor); a model implements only ``predict``, ``jacobian``
and ``noise_covariance``. :class:`PositionMeasurement` is the reference implementation.
An :class:`Observation` is one measured value with its epoch and model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .state import FRAMES


@runtime_checkable
class MeasurementModel(Protocol):
    """Contract of a measurement model used by the filters.

    Attributes
    ----------
    name : str
        Name reported in the filter's records ("position", "range_dss14").
    dim : int
        Measurement dimension m.
    """

    name: str
    dim: int

    def predict(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """Predicted measurement h(t, x).

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (n,) or (k, n)
            State(s).

        Returns
        -------
        ndarray (m,) or (k, m)
            h(t, x) per state.
        """

    def jacobian(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """H = ∂h/∂x at one state.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (n,)
            State.

        Returns
        -------
        ndarray (m, n)
            The Jacobian.
        """

    def noise_covariance(self) -> np.ndarray:
        """Measurement noise covariance R.

        Returns
        -------
        ndarray (m, m)
            R [measurement unit^2], symmetric positive definite.
        """

    def residual(self, z: np.ndarray, zhat: np.ndarray) -> np.ndarray:
        """z - zhat, with angles wrapped to (-π, π] where the model has angles.

        Parameters
        ----------
        z : ndarray (m,) or (k, m)
            Measured value(s).
        zhat : ndarray (m,) or (k, m)
            Predicted value(s).

        Returns
        -------
        ndarray (m,) or (k, m)
            The residual(s).
        """

    def simulate(self, t_s: float, x_true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A noisy observable made from the true state.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x_true : ndarray (n,)
            True state.
        rng : numpy.random.Generator
            Source of the noise.

        Returns
        -------
        ndarray (m,)
            h(t, x_true) + n, n ~ N(0, R).
        """


@runtime_checkable
class Propagator(Protocol):
    """Contract of the dynamics used by the filters and the batch fit."""

    def propagate(self, t0_s: float, t1_s: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One state and its state-transition matrix from t0 to t1.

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
            Φ(t1, t0) = ∂x1/∂x.
        """

    def propagate_points(self, t0_s: float, t1_s: float, points: np.ndarray) -> np.ndarray:
        """Many states from t0 to t1 in one call (the UKF's sigma points).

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


class MeasurementBase:
    """Bookkeeping shared by measurement models: residual, simulator, checks.

    A subclass sets ``name`` and ``dim`` and implements ``predict``, ``jacobian`` and
    ``noise_covariance``; it overrides ``residual`` only when it has angles.
    """

    name = "measurement"
    dim = 0

    def residual(self, z: np.ndarray, zhat: np.ndarray) -> np.ndarray:
        """z - zhat (no angles).

        Parameters
        ----------
        z : ndarray (m,) or (k, m)
            Measured value(s).
        zhat : ndarray (m,) or (k, m)
            Predicted value(s).

        Returns
        -------
        ndarray (m,) or (k, m)
            z - zhat.
        """
        return np.asarray(z, dtype=float) - np.asarray(zhat, dtype=float)

    def simulate(self, t_s: float, x_true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """h(t, x_true) plus Gaussian noise drawn with R's Cholesky factor.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x_true : ndarray (n,)
            True state.
        rng : numpy.random.Generator
            Source of the noise.

        Returns
        -------
        ndarray (m,)
            The simulated measurement.
        """
        chol = np.linalg.cholesky(self.noise_covariance())
        return self.predict(t_s, x_true) + chol @ rng.standard_normal(self.dim)


class PositionMeasurement(MeasurementBase):
    """z = r + n: the position components of the state, in the state's frame.

    Parameters
    ----------
    n : int
        State length (the position is components 0-2).
    sigma_m : float, optional
        Noise sigma per axis [m] (R = sigma^2 I); give this or ``covariance_m2``.
    covariance_m2 : array_like (3, 3), optional
        A full noise covariance [m^2] (correlated axes).
    frame : str, default "inertial"
        One of :data:`FRAMES`: the frame of the state (nothing is converted).
    name : str, default "position"
        Name in the filter's records.
    """

    dim = 3

    def __init__(self, n, sigma_m=None, covariance_m2=None, frame="inertial", name="position"):
        if frame not in FRAMES:
            raise ValueError(f"PositionMeasurement frame {frame!r}: valid frames are {FRAMES}")
        if (sigma_m is None) == (covariance_m2 is None):
            raise ValueError("PositionMeasurement: give exactly one of sigma_m, covariance_m2")
        if sigma_m is not None:
            if not (np.isfinite(sigma_m) and sigma_m > 0.0):
                raise ValueError(f"PositionMeasurement: sigma_m must be > 0, got {sigma_m}")
            cov = float(sigma_m) ** 2 * np.eye(3)
        else:
            cov = np.asarray(covariance_m2, dtype=float).reshape(3, 3)
            np.linalg.cholesky(cov)  # raises LinAlgError when not positive definite
        if n < 3:
            raise ValueError(f"PositionMeasurement: state length n must be >= 3, got {n}")
        self.n = int(n)
        self.frame = frame
        self.name = name
        self._cov = cov
        self._h = np.zeros((3, self.n))
        self._h[:, :3] = np.eye(3)

    def predict(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """The position components.

        Parameters
        ----------
        t_s : float
            Epoch [s] (unused).
        x : ndarray (n,) or (k, n)
            State(s).

        Returns
        -------
        ndarray (3,) or (k, 3)
            r [m].
        """
        return np.asarray(x, dtype=float)[..., :3].copy()

    def jacobian(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """[I 0].

        Parameters
        ----------
        t_s : float
            Epoch [s] (unused).
        x : ndarray (n,)
            State (unused).

        Returns
        -------
        ndarray (3, n)
            H.
        """
        return self._h.copy()

    def noise_covariance(self) -> np.ndarray:
        """R.

        Returns
        -------
        ndarray (3, 3)
            R [m^2].
        """
        return self._cov.copy()


@dataclass(frozen=True)
class Observation:
    """One measured value, its epoch and its model.

    Parameters
    ----------
    t_s : float
        Epoch [s].
    z : ndarray (m,)
        Measured value.
    model : MeasurementModel
        Its model.
    """

    t_s: float
    z: np.ndarray
    model: MeasurementModel
