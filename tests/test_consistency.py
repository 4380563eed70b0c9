"""NEES and NIS (issue 13): the chi-square band of an ensemble mean, and 200 Monte Carlo
runs of the EKF: consistent with the right process noise, refuted with a Q 10x too small."""

import numpy as np
from estimation_cases import N_EPOCHS, N_RUNS, monte_carlo
from scipy.stats import chi2

from relaysim.estimation.consistency import (
    chi2_band,
    consistency_check,
    normalized_squared,
    record_nis,
)
from relaysim.estimation.ekf import ExtendedKalmanFilter
from relaysim.estimation.models import Observation, PositionMeasurement
from relaysim.estimation.propagators import LinearPropagator


def _nees(q_factor):
    errors, covs, _ = monte_carlo(q_factor)
    return normalized_squared(errors, covs)


def test_normalized_squared_against_a_direct_solve():
    rng = np.random.default_rng(11)
    a = rng.standard_normal((4, 5, 5))
    p = a @ np.swapaxes(a, 1, 2) + np.eye(5)
    e = rng.standard_normal((4, 5))
    direct = [e[i] @ np.linalg.solve(p[i], e[i]) for i in range(4)]
    assert np.allclose(normalized_squared(e, p), direct, rtol=1e-12, atol=0.0)
    # one covariance broadcast over many errors
    assert np.allclose(normalized_squared(e, p[0]), [x @ np.linalg.solve(p[0], x) for x in e])


def test_band_of_the_ensemble_mean():
    lo, hi = chi2_band(6, 200)
    assert np.isclose(lo, chi2.ppf(0.025, 1200) / 200) and np.isclose(
        hi, chi2.ppf(0.975, 1200) / 200
    )
    assert lo < 6.0 < hi and hi - lo < 1.0
    lo1, hi1 = chi2_band(3)  # one run
    assert np.isclose(lo1, 0.2158, atol=1e-4) and np.isclose(hi1, 9.3484, atol=1e-4)
    # truly chi2 values land in band at ~95 % of epochs
    rng = np.random.default_rng(12)
    values = rng.chisquare(6, size=(200, 400))
    assert abs(consistency_check(values, 6).fraction_in_band - 0.95) < 0.04


def test_nees_of_a_correct_filter_is_in_band():
    # 120 epochs: with p = 0.95 per epoch, >= 90 % in band fails by chance ~1 % of the
    # time for independent epochs (60 epochs: ~8 %); seeds 2024, 1, 2, 3 gave
    # 95.8, 93.3, 95.0, 94.2 %
    res = consistency_check(_nees(1.0), 6)
    assert res.n_runs == N_RUNS and res.mean.shape == (N_EPOCHS,)
    assert res.status == "consistent" and res.fraction_in_band >= 0.9, res.message
    print(res.message)


def test_nees_of_a_filter_with_q_ten_times_too_small_leaves_the_band():
    res = consistency_check(_nees(0.1), 6)
    assert res.status == "inconsistent" and res.fraction_in_band < 0.5, res.message
    assert np.sum(res.mean > res.upper) > 0.5 * N_EPOCHS  # optimistic: errors beyond sigma
    print(res.message)


def test_nis_consistent_and_inconsistent():
    _, _, nis_ok = monte_carlo(1.0)
    _, _, nis_bad = monte_carlo(0.1)
    ok, bad = consistency_check(nis_ok, 3), consistency_check(nis_bad, 3)
    assert ok.status == "consistent", ok.message
    assert bad.status == "inconsistent", bad.message
    print(ok.message, "|", bad.message)


def test_record_nis_of_one_run():
    model = PositionMeasurement(6, sigma_m=1.0)
    f = np.zeros((6, 6))
    f[:3, 3:] = np.eye(3)
    obs = [Observation(float(k), np.zeros(3), model) for k in range(1, 4)]
    res = ExtendedKalmanFilter(LinearPropagator(f)).run(0.0, np.zeros(6), np.eye(6), obs)
    nis, dim = record_nis(res)
    assert nis.shape == (3,) and np.all(nis == 0.0) and np.all(dim == 3)
