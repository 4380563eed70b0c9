"""A linear-Gaussian tracking case and its Monte Carlo, shared by the estimation tests.

A 3-D constant-velocity target measured in position (σ 10 m) every 60 s for 120 epochs,
driven by white acceleration noise (q = 1e-4 m²/s³), with an impulsive manoeuvre at
epoch 30 (0.1 m/s planned, 2 cm/s execution error per axis). The truth is drawn from the
a priori; the filter is the EKF, whose process noise may be mistuned by a factor.
:func:`member` is one run; :func:`monte_carlo` draws N runs from one generator and
:func:`case_run` one from its own seed (a CaseRun, for ``run_monte_carlo``).
"""

from functools import lru_cache

import numpy as np

from relaysim.estimation.ekf import ExtendedKalmanFilter
from relaysim.estimation.ensemble import case_run_from
from relaysim.estimation.kalman import FilterResult
from relaysim.estimation.lincov import linear_covariance, maneuver_covariance, reference_steps
from relaysim.estimation.models import Observation, PositionMeasurement
from relaysim.estimation.process_noise import WhiteNoiseAcceleration
from relaysim.estimation.propagators import LinearPropagator, constant_velocity_matrix
from relaysim.estimation.state import StateLayout

DT_S = 60.0
N_EPOCHS = 120
MANEUVER_EPOCH = 30
Q_M2_S3 = 1e-4
DV_M_S = np.array([0.1, 0.0, 0.0])
DV_SIGMA_M_S = 0.02
N_RUNS = 200

LAYOUT = StateLayout()
X0 = LAYOUT.a_priori_state([1.0e5, -2.0e4, 3.0e3], [1.5, -0.7, 0.2])
P0 = LAYOUT.a_priori_covariance(position_sigma_m=100.0, velocity_sigma_m_s=0.5)
PROP = LinearPropagator(constant_velocity_matrix(6))
MODEL = PositionMeasurement(6, sigma_m=10.0)
Q_TRUTH = WhiteNoiseAcceleration(Q_M2_S3)
M_COV = maneuver_covariance(6, DV_SIGMA_M_S)
TIMES_S = DT_S * np.arange(1, N_EPOCHS + 1)
T_MANEUVER_S = float(TIMES_S[MANEUVER_EPOCH])


def lincov(q_factor=1.0):
    """LinCov of the case for a filter whose Q is q_factor times the truth's."""
    steps = reference_steps(
        PROP,
        0.0,
        X0,
        [(t, MODEL) for t in TIMES_S],
        q_truth=Q_TRUTH,
        q_filter=Q_TRUTH.scaled(q_factor),
        maneuvers={T_MANEUVER_S: M_COV},
    )
    return linear_covariance(P0, steps)


def member(rng, q_factor=1.0):
    """One EKF run on a truth drawn with ``rng``: its FilterResult and the truths (T, 6)."""
    truth = X0 + np.linalg.cholesky(P0) @ rng.standard_normal(6)
    chol_q = np.linalg.cholesky(Q_TRUTH(DT_S))
    ekf = ExtendedKalmanFilter(PROP, Q_TRUTH.scaled(q_factor), gate_probability=None)
    ekf.reset(0.0, X0, P0)
    t, records, truths = 0.0, [], np.empty((N_EPOCHS, 6))
    for k, t_k in enumerate(TIMES_S):
        truth, _ = PROP.propagate(t, t_k, truth)
        truth = truth + chol_q @ rng.standard_normal(6)
        if k == MANEUVER_EPOCH:
            truth[3:6] += DV_M_S + DV_SIGMA_M_S * rng.standard_normal(3)
            ekf.maneuver(t_k, DV_M_S, M_COV)
        records.append(ekf.update(Observation(t_k, MODEL.simulate(t_k, truth, rng), MODEL)))
        truths[k] = truth
        t = t_k
    result = FilterResult("ok", "ok", tuple(records), ekf.t_s, ekf.x.copy(), ekf.P.copy())
    return result, truths


def case_run(seed, q_factor=1.0):
    """One Monte Carlo member (CaseRun) from its own seed, for run_monte_carlo."""
    result, truths = member(np.random.default_rng(seed), q_factor)
    truth_at = dict(zip(TIMES_S.tolist(), truths, strict=True)).__getitem__
    return case_run_from(result, truth_at, LAYOUT.names)


@lru_cache(maxsize=4)
def monte_carlo(q_factor=1.0, seed=2024, n_runs=N_RUNS):
    """Errors (N, T, 6), covariances (N, T, 6, 6) and NIS (N, T) of the EKF runs."""
    rng = np.random.default_rng(seed)
    errors = np.empty((n_runs, N_EPOCHS, 6))
    covs = np.empty((n_runs, N_EPOCHS, 6, 6))
    nis = np.empty((n_runs, N_EPOCHS))
    for run in range(n_runs):
        result, truths = member(rng, q_factor)
        errors[run] = np.array([r.x for r in result.records]) - truths
        covs[run] = np.array([r.covariance for r in result.records])
        nis[run] = [r.nis for r in result.records]
    return errors, covs, nis
