"""What a navigation filter reports: one record per range, the run's result, observability.

:class:`NavRecord` is the filter after one relay range, with its errors against the
truth; :class:`NavigationResult` the run. :class:`ObservabilityReport` is the
Cramér-Rao view of the data the filter consumed: the information of every range mapped
to the a-priori epoch t0,

    J = Σ Φ(t_k, t0)ᵀ H_kᵀ R⁻¹ H_k Φ(t_k, t0),

with Φ and H_k along one trajectory, the filter's final estimate carried back to t0
(:meth:`relaysim.estimation.navigation.NavigationFilter.information`), reported without
and with the a priori (:func:`observability_report`). The process noise is left out of J: it
is the information of the ranges through deterministic dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .covariance import symmetrize
from .information import CramerRaoResult, cramer_rao_bound


@dataclass(frozen=True)
class NavRecord:
    """The navigation filter after one measurement: a relay range, or scheduled tracking.

    Parameters
    ----------
    t_s : float
        The measurement's epoch (a range's tag epoch) [s].
    orbiter, probe : str
        The two ends of the exchange ("" for the probe of DSN tracking or an image).
    x : ndarray (n,)
        State estimate after the update (the prior when edited) [state units].
    sigma : ndarray (n,)
        sqrt(diag P) [state units].
    position_error_m : float
        |r̂ − r| in the filter's frame [m].
    position_sigma_m : float
        sqrt(trace) of the position block of P [m].
    velocity_error_m_s : float
        |v̂ − v| in the filter's frame [m/s].
    velocity_sigma_m_s : float
        sqrt(trace) of the velocity block of P [m/s].
    nees : float
        (x̂ − x)ᵀ P⁻¹ (x̂ − x) of the full state, parameters included [-] (chi2(n)).
    nis : float
        The measurement's normalised innovation squared [-] (chi2 of its dimension).
    innovation_m : float
        z − h(x⁻) before the update, its first component [m; m/s for Doppler, rad for
        an image].
    edited : bool
        Whether the gate refused the measurement.
    recovery : str
        "" or what the positive-definiteness recovery did in this update.
    parameter_errors : dict of str to float
        x̂ − truth of each estimated parameter, by state name [its unit].
    measurement : str, default "range"
        "range" (the relay's), or the tracking model's name (``dsn_range_<station>``,
        ``dsn_doppler_<station>``, ``camera``).
    """

    t_s: float
    orbiter: str
    probe: str
    x: np.ndarray
    sigma: np.ndarray
    position_error_m: float
    position_sigma_m: float
    velocity_error_m_s: float
    velocity_sigma_m_s: float
    nees: float
    nis: float
    innovation_m: float
    edited: bool
    recovery: str
    parameter_errors: dict
    measurement: str = "range"


@dataclass(frozen=True)
class ObservabilityReport:
    """Which states the ranges determine: the Cramér-Rao bound of the data at t0.

    Parameters
    ----------
    status : str
        "ok" (the data alone determine every state) or "rank-deficient".
    message : str
        The rank, condition and unobservable states, or the weakest direction.
    names : tuple of str
        State names.
    information : ndarray (n, n)
        J, the data's information mapped to t0 [1 / state units^2].
    rank : int
        Rank of J (unit-diagonal form, :func:`~relaysim.estimation.information.
        cramer_rao_bound`).
    condition : float
        Its condition number (inf when rank-deficient).
    unobservable : tuple of str
        States lying mostly in J's null space.
    weakest : dict of str to float
        The unit-diagonal J's eigenvector of the smallest eigenvalue: its components
        above 0.3 in magnitude, by state name (the direction the data see least).
    rank_with_apriori : int
        Rank of J + P0⁻¹ (always n).
    condition_with_apriori : float
        Its condition number (unit-diagonal form).
    bound_sigma : ndarray (n,)
        sqrt(diag((P0⁻¹ + J)⁻¹)), the bound with the a priori [state units].
    bound_sigma_data : ndarray (n,)
        sqrt(diag(J⁻¹)) of the data alone (of the pseudo-inverse when rank-deficient).
    """

    status: str
    message: str
    names: tuple
    information: np.ndarray
    rank: int
    condition: float
    unobservable: tuple
    weakest: dict
    rank_with_apriori: int
    condition_with_apriori: float
    bound_sigma: np.ndarray
    bound_sigma_data: np.ndarray


@dataclass(frozen=True)
class NavigationResult:
    """A navigation filter's run over one orbiter's ranges.

    Parameters
    ----------
    status : str
        "ok", "no-data" (no range was processed), "not-positive-definite" (the
        covariance could not be mended; the run stopped there) or "doubtful" (the
        filter's own statistics doubt it: many ranges edited, or NIS out of its band).
    message : str
        Why the status is not "ok" ("ok" otherwise).
    orbiter : str
        The orbiter navigated.
    filter : str
        "ekf" or "ukf".
    frame : str
        The state's frame, "rotating" or "inertial".
    records : tuple of NavRecord
        One per range processed.
    t_s : float
        Epoch of the final state [s].
    x : ndarray (n,)
        Final estimate.
    covariance : ndarray (n, n)
        Final covariance.
    x_true : ndarray (n,)
        The truth at ``t_s``.
    names : tuple of str
        State names.
    units : tuple of str
        State units.
    observability : ObservabilityReport
        The data's information at t0 and its bounds.
    n_edited : int
        Ranges the gate refused.
    n_recovered : int
        Updates whose covariance had to be mended.
    """

    status: str
    message: str
    orbiter: str
    filter: str
    frame: str
    records: tuple
    t_s: float
    x: np.ndarray
    covariance: np.ndarray
    x_true: np.ndarray
    names: tuple
    units: tuple
    observability: ObservabilityReport
    n_edited: int
    n_recovered: int


def observability_report(information, p_apriori, names) -> ObservabilityReport:
    """The Cramér-Rao bound of J without and with the a priori, and its weak directions.

    Parameters
    ----------
    information : ndarray (n, n)
        The data's information J at t0.
    p_apriori : ndarray (n, n)
        The a-priori covariance P0.
    names : sequence of str
        State names.

    Returns
    -------
    ObservabilityReport
        Rank, condition and unobservable states of J; rank and condition of J + P0⁻¹;
        the bounds' sigmas.
    """
    names = tuple(names)
    j = symmetrize(np.asarray(information, dtype=float))
    data: CramerRaoResult = cramer_rao_bound(j, p_apriori, names)
    joint: CramerRaoResult = cramer_rao_bound(j + np.linalg.inv(p_apriori), None, names)
    d = np.diag(j)
    scale = 1.0 / np.sqrt(np.where(d > 0.0, d, 1.0))
    w, v = np.linalg.eigh(j * np.outer(scale, scale))
    weakest = {nm: float(c) for nm, c in zip(names, v[:, 0], strict=True) if abs(c) > 0.3}
    direction = ", ".join(f"{c:+.2f} {nm}" for nm, c in weakest.items())
    ratio = w[0] / w[-1] if w[-1] > 0.0 else 0.0
    if data.status == "ok":
        message = (
            f"rank {data.rank} of {len(names)}, condition {data.condition:.3g}; weakest "
            f"direction ({ratio:.2g} of the strongest): {direction}"
        )
    else:
        message = f"{data.message}; weakest direction: {direction}"
    return ObservabilityReport(
        status=data.status,
        message=message,
        names=names,
        information=j,
        rank=data.rank,
        condition=data.condition,
        unobservable=data.unobservable,
        weakest=weakest,
        rank_with_apriori=joint.rank,
        condition_with_apriori=joint.condition,
        bound_sigma=np.sqrt(np.diag(data.covariance_with_apriori)),
        bound_sigma_data=np.sqrt(np.abs(np.diag(data.covariance))),
    )


__all__ = [
    "NavRecord",
    "NavigationResult",
    "ObservabilityReport",
    "observability_report",
]
