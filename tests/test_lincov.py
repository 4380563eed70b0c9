"""Linear covariance analysis (issue 13, seed 001 / ODTBX): the partitions sum to the true
covariance, the true equals the formal covariance when the filter's model is the truth's,
and 200 Monte Carlo runs of the same filter scatter as LinCov's true covariance says,
also for a mistuned filter whose formal covariance is wrong."""

import numpy as np
import pytest
from estimation_cases import MANEUVER_EPOCH, N_EPOCHS, N_RUNS, lincov, monte_carlo
from scipy.stats import chi2

from relaysim.estimation.lincov import PARTITIONS, LinCovStep, linear_covariance
from relaysim.estimation.process_noise import WhiteNoiseAcceleration, white_noise_acceleration

#: per-diagonal band of the mean of N squared N(0, σ²) errors over σ², 99.9 % two-sided
BAND = (chi2.ppf(0.0005, N_RUNS) / N_RUNS, chi2.ppf(0.9995, N_RUNS) / N_RUNS)
#: epochs compared: early, just before and after the manoeuvre, the end
EPOCHS = (5, MANEUVER_EPOCH - 1, MANEUVER_EPOCH, N_EPOCHS - 1)


def _normalised(a, b):
    """max |a - b| / sqrt(b_ii b_jj) over a stack of covariances."""
    d = np.sqrt(np.diagonal(b, axis1=-2, axis2=-1))
    return float(np.max(np.abs(a - b) / (d[..., :, None] * d[..., None, :])))


@pytest.mark.parametrize("q_factor", [1.0, 0.1, 10.0])
def test_partitions_sum_to_the_true_covariance(q_factor):
    res = lincov(q_factor)
    assert res.status == "ok" and res.true.shape == (N_EPOCHS, 6, 6)
    assert _normalised(res.partition_sum(), res.true) < 1e-12
    assert np.max(np.abs(res.partition_sum() - res.true)) < 1e-12 * np.max(np.abs(res.true))
    shares = res.variances()
    assert set(shares) == set(PARTITIONS)
    for name in PARTITIONS:  # each source is a covariance in its own right
        assert np.all(shares[name] >= -1e-12 * res.true.max()), name
    # the manoeuvre partition is zero before the burn and not after it
    assert np.all(shares["maneuver"][:MANEUVER_EPOCH] == 0.0)
    assert np.all(shares["maneuver"][MANEUVER_EPOCH:, 3:6] > 0.0)


def test_true_equals_formal_when_the_filter_model_is_the_truth():
    res = lincov(1.0)
    assert _normalised(res.formal, res.true) < 1e-12
    wrong = lincov(0.1)
    assert _normalised(wrong.formal, wrong.true) > 0.3  # a mistuned filter is optimistic
    assert np.all(np.diagonal(wrong.formal[-1]) < np.diagonal(wrong.true[-1]))


@pytest.mark.parametrize("q_factor", [1.0, 0.1])
def test_monte_carlo_scatter_matches_lincov_true_covariance(q_factor):
    errors, _, _ = monte_carlo(q_factor)
    res = lincov(q_factor)
    for k in EPOCHS:
        ratio = np.mean(errors[:, k, :] ** 2, axis=0) / np.diagonal(res.true[k])
        assert np.all((ratio > BAND[0]) & (ratio < BAND[1])), (k, ratio, BAND)
        sample = errors[:, k, :].T @ errors[:, k, :] / N_RUNS
        # off-diagonal correlations within ~4 standard errors of 1/sqrt(N)
        d = np.sqrt(np.diagonal(res.true[k]))
        corr_err = np.abs(sample - res.true[k]) / np.outer(d, d)
        assert np.max(corr_err) < 4.0 * np.sqrt(2.0 / N_RUNS), (k, np.max(corr_err))


def test_monte_carlo_refutes_the_formal_covariance_of_a_mistuned_filter():
    # the same comparison against the filter's own covariance fails: the check can fail
    errors, _, _ = monte_carlo(0.1)
    res = lincov(0.1)
    k = EPOCHS[-1]
    ratio = np.mean(errors[:, k, :] ** 2, axis=0) / np.diagonal(res.formal[k])
    assert np.any(ratio > BAND[1]), ratio


def test_process_noise_equals_the_integral_of_the_continuous_noise():
    # Q(dt) = int_0^dt Phi(s) G q G^T Phi(s)^T ds for the double integrator (Gauss-Legendre)
    q, dt = 3e-6, 420.0
    g = np.zeros((6, 3))
    g[3:, :] = np.eye(3)
    nodes, weights = np.polynomial.legendre.leggauss(8)
    s_all = 0.5 * dt * (nodes + 1.0)
    total = np.zeros((6, 6))
    for s, w in zip(s_all, weights * 0.5 * dt, strict=True):
        phi = np.eye(6)
        phi[:3, 3:] = s * np.eye(3)
        total += w * phi @ g @ (q * np.eye(3)) @ g.T @ phi.T
    assert np.max(np.abs(white_noise_acceleration(dt, q) - total)) < 1e-14 * np.max(total)
    model = WhiteNoiseAcceleration(q, n=8, parameter_psd=(2.0, 0.0))
    qq = model(dt)
    assert qq[6, 6] == 2.0 * dt and qq[7, 7] == 0.0 and np.all(qq[:6, 6:] == 0.0)
    # never a fixed Q: two steps of dt/2 with propagation between equal one step of dt
    phi = np.eye(8)
    phi[:3, 3:6] = 0.5 * dt * np.eye(3)
    two = phi @ model(0.5 * dt) @ phi.T + model(0.5 * dt)
    assert np.max(np.abs(two - qq)) < 1e-12 * np.max(qq)


def test_measurement_free_steps_and_a_singular_innovation():
    steps = [LinCovStep(1.0, np.eye(2), q_truth=np.eye(2) * 0.5)]
    res = linear_covariance(np.eye(2), steps)
    assert np.allclose(res.true[0], 1.5 * np.eye(2)) and np.allclose(
        res.partitions["process"][0], 0.5 * np.eye(2)
    )
    bad = [LinCovStep(1.0, np.eye(2), h=np.zeros((1, 2)), r_truth=np.zeros((1, 1)))]
    res = linear_covariance(np.eye(2), bad)
    assert res.status == "singular-innovation" and "t = 1.0 s" in res.message
