"""Linear covariance analysis along a reference trajectory (seed 001, as in ODTBX).

A filter with its own model (P̄_f, Q_f, R_f, manoeuvre covariance M_f) runs along a
reference trajectory; the truth has (P̄, Q, R, M). The filter's gain comes from its own
(formal) covariance,

    P_f ← Φ P_f Φᵀ + Q_f + M_f,    K = P_f Hᵀ (H P_f Hᵀ + R_f)⁻¹,
    P_f ← (I − KH) P_f (I − KH)ᵀ + K R_f Kᵀ,

and the true covariance of its error, P = E[e eᵀ], follows the same recursion with the
truth's Q, R and M but the filter's K. Being linear in its sources, P is the sum of
partitions (:data:`PARTITIONS`), each propagated by Φ and updated by
(I − KH) Pᵢ (I − KH)ᵀ:

- "apriori": starts at P̄, nothing added;
- "measurement": starts at 0, K R Kᵀ added at each update;
- "process": starts at 0, Q(Δt) added at each step;
- "maneuver": starts at 0, M added at each impulsive manoeuvre (Δv execution error).

:func:`linear_covariance` computes the formal covariance, the true covariance by its own
recursion and the partitions, so that their sum can be checked against it; when the
filter's model is the truth's, the true covariance equals the formal one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .covariance import joseph_update, symmetrize

PARTITIONS = ("apriori", "measurement", "process", "maneuver")
"""Sources of the true covariance, in the order of :attr:`LinCovResult.partitions`."""


@dataclass(frozen=True)
class LinCovStep:
    """One epoch of the reference: the step to it, and what happens at it.

    Parameters
    ----------
    t_s : float
        Epoch [s].
    phi : ndarray (n, n)
        Φ(t_k, t_{k−1}) of the step to this epoch (I for the first epoch at t0).
    q_truth : ndarray (n, n), optional
        The truth's process noise over the step; None for none.
    q_filter : ndarray (n, n), optional
        The filter's; None means the truth's.
    h : ndarray (m, n), optional
        Measurement Jacobian at the reference; None when nothing is measured.
    r_truth : ndarray (m, m), optional
        The truth's measurement noise (required with ``h``).
    r_filter : ndarray (m, m), optional
        The filter's; None means the truth's.
    maneuver_truth : ndarray (n, n), optional
        Execution-error covariance of an impulsive manoeuvre at this epoch (applied after
        the step, before the measurement), e.g. :func:`maneuver_covariance`.
    maneuver_filter : ndarray (n, n), optional
        The filter's; None means the truth's.
    """

    t_s: float
    phi: np.ndarray
    q_truth: np.ndarray | None = None
    q_filter: np.ndarray | None = None
    h: np.ndarray | None = None
    r_truth: np.ndarray | None = None
    r_filter: np.ndarray | None = None
    maneuver_truth: np.ndarray | None = None
    maneuver_filter: np.ndarray | None = None


@dataclass(frozen=True)
class LinCovResult:
    """Formal and true covariances, and the true covariance's partitions, per epoch.

    Parameters
    ----------
    status : str
        "ok" or "singular-innovation" (the run stopped at that epoch).
    message : str
        Why the status is not "ok" ("ok" otherwise).
    t_s : ndarray (N,)
        Epochs [s].
    formal : ndarray (N, n, n)
        The filter's own covariance after each epoch.
    true : ndarray (N, n, n)
        The true error covariance after each epoch (its own recursion).
    partitions : dict of str to ndarray (N, n, n)
        The true covariance by source, keyed by :data:`PARTITIONS`.
    """

    status: str
    message: str
    t_s: np.ndarray
    formal: np.ndarray
    true: np.ndarray
    partitions: dict

    def partition_sum(self) -> np.ndarray:
        """Sum of the partitions, (N, n, n): equals :attr:`true`.

        Returns
        -------
        ndarray (N, n, n)
            Σ partitions.
        """
        return sum(self.partitions[name] for name in PARTITIONS)

    def variances(self) -> dict:
        """Diagonals of the partitions (the stacked plot of seed 001's Figs. 5, 7, 10).

        Returns
        -------
        dict of str to ndarray (N, n)
            Per partition, the variance of each state component [unit^2].
        """
        return {k: np.diagonal(v, axis1=1, axis2=2).copy() for k, v in self.partitions.items()}


def maneuver_covariance(n: int, sigma_m_s, velocity: slice = slice(3, 6)) -> np.ndarray:
    """Covariance of an impulsive Δv's execution error, per-axis sigma, (n, n).

    Parameters
    ----------
    n : int
        State length.
    sigma_m_s : float or array_like (3,)
        Execution-error sigma per axis [m/s] (seed 001: 1 mm/s).
    velocity : slice, default slice(3, 6)
        The velocity components of the state.

    Returns
    -------
    ndarray (n, n)
        diag(sigma^2) on the velocity block [m^2/s^2], zeros elsewhere.
    """
    m = np.zeros((n, n))
    idx = np.arange(n)[velocity]
    m[idx, idx] = np.broadcast_to(np.asarray(sigma_m_s, dtype=float), (3,)) ** 2
    return m


def linear_covariance(p0_truth, steps, p0_filter=None) -> LinCovResult:
    """Formal covariance, true covariance and its partitions along the steps.

    Parameters
    ----------
    p0_truth : array_like (n, n)
        The truth's a-priori covariance (the spread of the initial error).
    steps : sequence of LinCovStep
        Epochs in time order; the first may be t0 itself with Φ = I.
    p0_filter : array_like (n, n), optional
        The filter's a-priori covariance; None means the truth's.

    Returns
    -------
    LinCovResult
        Covariances after each epoch's update.
    """
    p_true = symmetrize(np.array(p0_truth, dtype=float))
    p_formal = p_true.copy() if p0_filter is None else symmetrize(np.array(p0_filter, dtype=float))
    n = p_true.shape[0]
    parts = {name: np.zeros((n, n)) for name in PARTITIONS}
    parts["apriori"] = p_true.copy()
    out_t, out_f, out_p, out_parts = [], [], [], {name: [] for name in PARTITIONS}
    status, message = "ok", "ok"
    for step in steps:
        phi = np.asarray(step.phi, dtype=float)
        p_formal = phi @ p_formal @ phi.T
        p_true = phi @ p_true @ phi.T
        for name in PARTITIONS:
            parts[name] = phi @ parts[name] @ phi.T
        for truth, filt, part in (
            (step.q_truth, step.q_filter, "process"),
            (step.maneuver_truth, step.maneuver_filter, "maneuver"),
        ):
            if truth is not None:
                p_true = p_true + truth
                parts[part] = parts[part] + truth
            filt = truth if filt is None else filt
            if filt is not None:
                p_formal = p_formal + filt
        if step.h is not None:
            h = np.asarray(step.h, dtype=float)
            r_t = np.asarray(step.r_truth, dtype=float)
            r_f = r_t if step.r_filter is None else np.asarray(step.r_filter, dtype=float)
            s = h @ p_formal @ h.T + r_f
            try:
                k = np.linalg.solve(s, h @ p_formal).T
            except np.linalg.LinAlgError:
                status, message = "singular-innovation", f"H P Hᵀ + R singular at t = {step.t_s} s"
                break
            p_formal = joseph_update(p_formal, k, h, r_f)
            p_true = joseph_update(p_true, k, h, r_t)
            zero = np.zeros_like(r_t)
            for name in PARTITIONS:
                parts[name] = joseph_update(
                    parts[name], k, h, r_t if name == "measurement" else zero
                )
        out_t.append(float(step.t_s))
        out_f.append(symmetrize(p_formal))
        out_p.append(symmetrize(p_true))
        for name in PARTITIONS:
            out_parts[name].append(symmetrize(parts[name]))
    shape = (0, n, n)
    return LinCovResult(
        status=status,
        message=message,
        t_s=np.array(out_t),
        formal=np.array(out_f).reshape(-1, n, n) if out_f else np.empty(shape),
        true=np.array(out_p).reshape(-1, n, n) if out_p else np.empty(shape),
        partitions={k: np.array(v).reshape(-1, n, n) for k, v in out_parts.items()},
    )


def reference_steps(propagator, t0_s, x0, epochs, q_truth=None, q_filter=None, maneuvers=None):
    """LinCov steps along a reference trajectory from a propagator and measurement models.

    Parameters
    ----------
    propagator : Propagator
        Dynamics; ``propagate`` gives the reference state and Φ of each step.
    t0_s : float
        Epoch of the reference's initial state [s].
    x0 : array_like (n,)
        Reference state at t0.
    epochs : sequence of (float, MeasurementModel or None)
        Epochs [s] in time order, each with the model measured there (None: none).
    q_truth : callable, optional
        dt_s -> the truth's Q (n, n); None for none.
    q_filter : callable, optional
        dt_s -> the filter's Q; None means ``q_truth``.
    maneuvers : dict of float to ndarray (n, n), optional
        Epoch [s] -> execution-error covariance of a manoeuvre there (the filter's
        model is the truth's).

    Returns
    -------
    list of LinCovStep
        One step per epoch, H evaluated on the reference.
    """
    x, t = np.asarray(x0, dtype=float), float(t0_s)
    maneuvers = maneuvers or {}
    steps = []
    for t_k, model in epochs:
        x, phi = propagator.propagate(t, t_k, x)
        dt, t = t_k - t, float(t_k)
        qt = q_truth(dt) if q_truth is not None else None
        qf = q_filter(dt) if q_filter is not None else None
        h = None if model is None else np.asarray(model.jacobian(t, x), dtype=float)
        r = None if model is None else np.asarray(model.noise_covariance(), dtype=float)
        steps.append(LinCovStep(t, phi, qt, qf, h, r, None, maneuvers.get(t), None))
    return steps
