"""What every sequential filter shares: the Joseph update, the gate, records, the run loop.

:class:`SequentialFilter` keeps the bookkeeping: the current epoch, mean and covariance;
the time order and the checks of each measurement (a NaN, a wrong length or an epoch
before the filter's stops with an error naming the measurement); the prediction with
the process noise of the step, Q(Δt), added after the filter's own propagation; the
innovation gate (the measurement's NIS against the chi-square quantile of its
dimension, an edited measurement recorded with ``edited=True``, never dropped
silently); the positive-definiteness check with its recovery; and one frozen
:class:`FilterRecord` per measurement. A filter implements only the rule:
``_predict_impl`` (mean and covariance at t1 before Q), ``_innovation_impl``
(innovation and its covariance S) and ``_update_impl``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .covariance import (
    DEFAULT_GATE_PROBABILITY,
    RECOVERIES,
    CovarianceError,
    checked_cholesky,
    gate_threshold,
    symmetrize,
)


@dataclass(frozen=True)
class FilterRecord:
    """The filter after one measurement (or after deciding to edit it).

    Parameters
    ----------
    t_s : float
        Epoch [s].
    measurement : str
        The measurement model's name.
    x : ndarray (n,)
        Mean after the measurement (the prior when edited).
    sigma : ndarray (n,)
        Standard deviations, sqrt(diag P) [state units].
    covariance : ndarray (n, n) or None
        P, when the filter stores full covariances.
    innovation : ndarray (m,)
        z − h(x⁻) (the UKF: z − the sigma points' mean).
    nis : float
        Normalised innovation squared yᵀ S⁻¹ y [-].
    dim : int
        Measurement dimension m (NIS ~ chi2(m)).
    edited : bool
        True when the gate refused the measurement (NIS > threshold).
    gate : float
        The threshold used (inf without a gate).
    recovery : str
        "" or what the positive-definiteness recovery did in this step.
    """

    t_s: float
    measurement: str
    x: np.ndarray
    sigma: np.ndarray
    covariance: np.ndarray | None
    innovation: np.ndarray
    nis: float
    dim: int
    edited: bool
    gate: float
    recovery: str


@dataclass(frozen=True)
class FilterResult:
    """A run of a filter over a sequence of observations.

    Parameters
    ----------
    status : str
        "ok" or "not-positive-definite" (the run stopped there).
    message : str
        Why the status is not "ok" ("ok" otherwise).
    records : tuple of FilterRecord
        One per processed observation.
    t_s : float
        Epoch of the final state [s].
    x : ndarray (n,)
        Final mean.
    covariance : ndarray (n, n)
        Final covariance.
    warnings : tuple of str
        Warnings of the filter's set-up (e.g. a negative sigma-point weight).
    """

    status: str
    message: str
    records: tuple
    t_s: float
    x: np.ndarray
    covariance: np.ndarray
    warnings: tuple = ()

    @property
    def n_edited(self) -> int:
        """Number of observations the gate edited.

        Returns
        -------
        int
            Count of records with ``edited``.
        """
        return sum(r.edited for r in self.records)

    @property
    def n_recovered(self) -> int:
        """Number of steps in which the covariance had to be mended.

        Returns
        -------
        int
            Count of records with a non-empty ``recovery``.
        """
        return sum(bool(r.recovery) for r in self.records)


class SequentialFilter:
    """Base of the EKF and the UKF: time order, checks, Q(Δt), the gate, records.

    Parameters
    ----------
    propagator : Propagator
        The dynamics (:class:`relaysim.estimation.models.Propagator`).
    process_noise : callable, optional
        dt_s -> Q (n, n), e.g. a :class:`~relaysim.estimation.process_noise.
        WhiteNoiseAcceleration`; None adds no process noise.
    gate_probability : float or None, default DEFAULT_GATE_PROBABILITY
        Chi-square probability of the innovation gate; None disables it.
    recovery : str, default "floor"
        Positive-definiteness recovery, one of :data:`RECOVERIES`.
    store_covariance : bool, default True
        Keep the full P in every record (else only sigma).
    """

    name = "sequential"

    def __init__(
        self,
        propagator,
        process_noise=None,
        gate_probability=DEFAULT_GATE_PROBABILITY,
        recovery="floor",
        store_covariance=True,
    ):
        if recovery not in RECOVERIES:
            raise ValueError(f"unknown recovery {recovery!r}; valid: {sorted(RECOVERIES)}")
        if gate_probability is not None and not 0.0 < gate_probability < 1.0:
            raise ValueError(f"gate_probability must be in (0, 1) or None: {gate_probability}")
        self.propagator = propagator
        self.process_noise = process_noise
        self.gate_probability = gate_probability
        self.recovery = recovery
        self.store_covariance = store_covariance
        self.warnings: tuple[str, ...] = ()
        self._notes: list[str] = []

    def reset(self, t0_s: float, x0: np.ndarray, p0: np.ndarray) -> None:
        """Start from an a-priori mean and covariance.

        Parameters
        ----------
        t0_s : float
            Epoch of the a priori [s].
        x0 : array_like (n,)
            A-priori mean.
        p0 : array_like (n, n)
            A-priori covariance, positive definite.
        """
        self.t_s = float(t0_s)
        self.x = np.array(x0, dtype=float)
        self.P = symmetrize(np.array(p0, dtype=float))
        n = self.x.shape[0]
        if self.P.shape != (n, n):
            raise ValueError(f"{self.name}: P0 has shape {self.P.shape}, x0 has length {n}")
        checked_cholesky(self.P, "none", t0_s)
        self._notes = []

    def predict(self, t1_s: float) -> None:
        """Move the mean and covariance to t1 (no-op when t1 is the current epoch).

        Parameters
        ----------
        t1_s : float
            Epoch [s], not before the filter's.
        """
        if t1_s < self.t_s:
            raise ValueError(f"{self.name}: cannot predict back from t = {self.t_s} to {t1_s} s")
        if t1_s == self.t_s:
            return
        x, p = self._predict_impl(self.t_s, t1_s)
        if self.process_noise is not None:
            p = p + self.process_noise(t1_s - self.t_s)
        self.t_s, self.x, self.P = float(t1_s), x, symmetrize(p)

    def maneuver(self, t_s: float, delta_v_m_s, covariance: np.ndarray) -> None:
        """Apply an impulsive manoeuvre: predict to t, add Δv and its execution covariance.

        Parameters
        ----------
        t_s : float
            Epoch of the burn [s], not before the filter's.
        delta_v_m_s : array_like (3,)
            Planned Δv [m/s], in the state's frame, added to components 3-5.
        covariance : ndarray (n, n)
            Execution-error covariance added to P (e.g.
            :func:`relaysim.estimation.lincov.maneuver_covariance`).
        """
        self.predict(t_s)
        self.x = self.x.copy()
        self.x[3:6] += np.asarray(delta_v_m_s, dtype=float)
        self.P = symmetrize(self.P + np.asarray(covariance, dtype=float))

    def update(self, observation) -> FilterRecord:
        """Predict to the observation's epoch, gate it, update, and record.

        Parameters
        ----------
        observation : Observation
            The measured value, its epoch and model.

        Returns
        -------
        FilterRecord
            The filter after this observation.
        """
        model, t = observation.model, float(observation.t_s)
        z = _checked_value(observation)
        if t < self.t_s:
            raise ValueError(
                f"{self.name}: measurement {model.name!r} at t = {t} s is before the filter's "
                f"epoch {self.t_s} s (observations must be in time order)"
            )
        self._notes = []
        self.predict(t)
        y, s, context = self._innovation_impl(t, z, model)
        nis = float(y @ np.linalg.solve(s, y))
        gate = gate_threshold(model.dim, self.gate_probability)
        edited = not nis <= gate
        if not edited:
            x, p = self._update_impl(t, y, s, model, context)
            _, self.P, note = checked_cholesky(symmetrize(p), self.recovery, t)
            self.x = x
            if note:
                self._notes.append(note)
        return FilterRecord(
            t_s=t,
            measurement=model.name,
            x=self.x.copy(),
            sigma=np.sqrt(np.diag(self.P)),
            covariance=self.P.copy() if self.store_covariance else None,
            innovation=y,
            nis=nis,
            dim=model.dim,
            edited=edited,
            gate=gate,
            recovery="; ".join(self._notes),
        )

    def run(self, t0_s: float, x0: np.ndarray, p0: np.ndarray, observations) -> FilterResult:
        """Filter a sequence of observations from an a priori.

        Parameters
        ----------
        t0_s : float
            Epoch of the a priori [s].
        x0 : array_like (n,)
            A-priori mean.
        p0 : array_like (n, n)
            A-priori covariance.
        observations : iterable of Observation
            In time order.

        Returns
        -------
        FilterResult
            Status, records, final state; a covariance that could not be mended stops
            the run with status "not-positive-definite" and the epoch in the message.
        """
        self.reset(t0_s, x0, p0)
        records = []
        status, message = "ok", "ok"
        try:
            for obs in observations:
                records.append(self.update(obs))
        except CovarianceError as exc:
            status, message = "not-positive-definite", str(exc)
        return FilterResult(
            status, message, tuple(records), self.t_s, self.x.copy(), self.P.copy(), self.warnings
        )

    def _predict_impl(self, t0_s, t1_s):
        raise NotImplementedError

    def _innovation_impl(self, t_s, z, model):
        raise NotImplementedError

    def _update_impl(self, t_s, y, s, model, context):
        raise NotImplementedError


def _checked_value(observation):
    model = observation.model
    z = np.asarray(observation.z, dtype=float).reshape(-1)
    if not math.isfinite(observation.t_s):
        raise ValueError(f"measurement {model.name!r}: epoch is not finite ({observation.t_s})")
    if z.shape != (model.dim,):
        raise ValueError(
            f"measurement {model.name!r} at t = {observation.t_s} s: expected {model.dim} "
            f"values, got {z.shape[0]}"
        )
    if not np.all(np.isfinite(z)):
        raise ValueError(f"measurement {model.name!r} at t = {observation.t_s} s: not finite {z}")
    return z
