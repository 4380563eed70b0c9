"""Estimation: snapshot trilateration from ranges, and sequential estimation (issue 13).

Sequential estimation is pure numerics: a state layout with parameters, process noise
from a continuous PSD, measurement and propagator contracts, the EKF and the UKF
(:data:`FILTERS`), batch least squares with the Cramér-Rao bound, linear covariance
analysis with its partitions, and NEES/NIS consistency checks.
"""

from .bounds import BoundResult, pdop, range_crlb
from .consistency import (
    ConsistencyResult,
    chi2_band,
    consistency_check,
    normalized_squared,
    record_nis,
)
from .covariance import RECOVERIES, CovarianceError, checked_cholesky, joseph_update
from .ekf import ExtendedKalmanFilter
from .ensemble import CaseRun, EnsembleStats, case_run_from, ensemble_stats, failed_run
from .fixes import BatchFixResult, FixResult
from .information import BatchResult, CramerRaoResult, batch_least_squares, cramer_rao_bound
from .kalman import FilterRecord, FilterResult, SequentialFilter
from .least_squares import least_squares_fix
from .lincov import (
    PARTITIONS,
    LinCovResult,
    LinCovStep,
    linear_covariance,
    maneuver_covariance,
    reference_steps,
)
from .models import (
    MeasurementBase,
    MeasurementModel,
    Observation,
    PositionMeasurement,
    Propagator,
)
from .process_noise import WhiteNoiseAcceleration, white_noise_acceleration
from .propagators import KeplerPropagator, LinearPropagator, constant_velocity_matrix
from .state import Parameter, StateLayout
from .trilateration import (
    FIX_METHODS,
    gauss_newton_batch,
    lls_batch,
    three_sphere_batch,
    trilaterate,
    trilaterate_batch,
)
from .ukf import UnscentedKalmanFilter

FILTERS = {"ekf": ExtendedKalmanFilter, "ukf": UnscentedKalmanFilter}
"""Sequential filters by the name a scenario gives."""


def make_filter(name: str, propagator, **options) -> SequentialFilter:
    """A sequential filter by name.

    Parameters
    ----------
    name : str
        A key of :data:`FILTERS` ("ekf", "ukf").
    propagator : Propagator
        The dynamics.
    **options
        Keyword options of the filter's constructor (process_noise, gate_probability,
        recovery, alpha, ...).

    Returns
    -------
    SequentialFilter
        The filter.
    """
    if name not in FILTERS:
        raise ValueError(f"unknown filter {name!r}; valid: {sorted(FILTERS)}")
    return FILTERS[name](propagator, **options)


__all__ = [
    "BoundResult",
    "pdop",
    "range_crlb",
    "FIX_METHODS",
    "BatchFixResult",
    "FixResult",
    "gauss_newton_batch",
    "least_squares_fix",
    "lls_batch",
    "three_sphere_batch",
    "trilaterate",
    "trilaterate_batch",
    "FILTERS",
    "make_filter",
    "BatchResult",
    "CaseRun",
    "EnsembleStats",
    "case_run_from",
    "ensemble_stats",
    "failed_run",
    "ConsistencyResult",
    "CovarianceError",
    "CramerRaoResult",
    "ExtendedKalmanFilter",
    "FilterRecord",
    "FilterResult",
    "KeplerPropagator",
    "LinCovResult",
    "LinCovStep",
    "LinearPropagator",
    "MeasurementBase",
    "MeasurementModel",
    "Observation",
    "PARTITIONS",
    "Parameter",
    "PositionMeasurement",
    "Propagator",
    "RECOVERIES",
    "SequentialFilter",
    "StateLayout",
    "UnscentedKalmanFilter",
    "WhiteNoiseAcceleration",
    "batch_least_squares",
    "checked_cholesky",
    "chi2_band",
    "consistency_check",
    "constant_velocity_matrix",
    "cramer_rao_bound",
    "joseph_update",
    "linear_covariance",
    "maneuver_covariance",
    "normalized_squared",
    "record_nis",
    "reference_steps",
    "white_noise_acceleration",
]
