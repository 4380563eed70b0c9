"""EKF (issue 13): equals the batch least-squares fit with a priori on a linear-Gaussian
problem; scalar sequential (whitened) updates equal the vector update; the innovation
gate edits an outlier and reports it; malformed measurements stop with a named error."""

import numpy as np
import pytest

from relaysim.estimation.covariance import CovarianceError, checked_cholesky, joseph_update
from relaysim.estimation.ekf import ExtendedKalmanFilter
from relaysim.estimation.information import batch_least_squares, cramer_rao_bound
from relaysim.estimation.models import Observation, PositionMeasurement
from relaysim.estimation.propagators import LinearPropagator, constant_velocity_matrix
from relaysim.estimation.state import Parameter, StateLayout

DT_S = 60.0
N_STEPS = 60


def _problem(seed=1, covariance_m2=None):
    """A 3-D constant-velocity target, position measured every minute, no process noise."""
    rng = np.random.default_rng(seed)
    layout = StateLayout()
    x0 = layout.a_priori_state([1.0e5, -2.0e4, 3.0e3], [1.5, -0.7, 0.2])
    p0 = layout.a_priori_covariance(position_sigma_m=1.0e3, velocity_sigma_m_s=1.0)
    prop = LinearPropagator(constant_velocity_matrix(6))
    if covariance_m2 is None:
        model = PositionMeasurement(6, sigma_m=10.0)
    else:
        model = PositionMeasurement(6, covariance_m2=covariance_m2)
    truth = x0 + np.linalg.cholesky(p0) @ rng.standard_normal(6)
    obs = []
    for k in range(1, N_STEPS + 1):
        t = k * DT_S
        xt, _ = prop.propagate(0.0, t, truth)
        obs.append(Observation(t, model.simulate(t, xt, rng), model))
    return x0, p0, prop, obs


def _assert_close(x_a, p_a, x_b, p_b, rel=1e-9):
    sigma = np.sqrt(np.diag(p_b))
    dx = np.max(np.abs(x_a - x_b) / sigma)
    dp = np.max(np.abs(p_a - p_b) / np.outer(sigma, sigma))
    assert dx < rel and dp < rel, (dx, dp)
    return dx, dp


def _batch_at_end(x0, p0, prop, obs):
    fit = batch_least_squares(0.0, x0, p0, obs, prop)
    assert fit.status == "ok", fit.message
    xf, phi = prop.propagate(0.0, obs[-1].t_s, fit.x)
    return xf, phi @ fit.covariance @ phi.T, fit


@pytest.mark.parametrize("sequential", [True, False])
def test_ekf_equals_batch_least_squares_with_apriori(sequential):
    x0, p0, prop, obs = _problem()
    res = ExtendedKalmanFilter(prop, sequential=sequential).run(0.0, x0, p0, obs)
    assert res.status == "ok" and res.n_edited == 0
    xf, pf, fit = _batch_at_end(x0, p0, prop, obs)
    dx, dp = _assert_close(res.x, res.covariance, xf, pf)
    # relative to the values themselves as well (the brief's "1e-9 relative")
    assert np.max(np.abs(res.x - xf)) < 1e-9 * np.max(np.abs(xf))
    assert np.max(np.abs(res.covariance - pf)) < 1e-9 * np.max(np.abs(pf))
    assert fit.iterations <= 2 and 0.8 < fit.residual_rms < 1.2


def test_correlated_noise_is_whitened_for_scalar_updates():
    cov = np.array([[100.0, 60.0, -20.0], [60.0, 81.0, 10.0], [-20.0, 10.0, 49.0]])
    x0, p0, prop, obs = _problem(seed=2, covariance_m2=cov)
    seq = ExtendedKalmanFilter(prop, sequential=True).run(0.0, x0, p0, obs)
    vec = ExtendedKalmanFilter(prop, sequential=False).run(0.0, x0, p0, obs)
    _assert_close(seq.x, seq.covariance, vec.x, vec.covariance)
    xf, pf, _ = _batch_at_end(x0, p0, prop, obs)
    _assert_close(seq.x, seq.covariance, xf, pf)


def test_gate_edits_an_injected_outlier_and_reports_it():
    x0, p0, prop, obs = _problem(seed=3)
    bad = 30
    outlier = Observation(obs[bad].t_s, obs[bad].z + np.array([0.0, 500.0, 0.0]), obs[bad].model)
    res = ExtendedKalmanFilter(prop).run(0.0, x0, p0, obs[:bad] + [outlier] + obs[bad + 1 :])
    rec = res.records[bad]
    assert res.n_edited == 1 and rec.edited and rec.measurement == "position"
    assert rec.nis > rec.gate > 20.0  # chi2(3) at 0.9999 is 21.1
    assert len(res.records) == len(obs)  # recorded, not dropped
    clean = ExtendedKalmanFilter(prop).run(0.0, x0, p0, obs[:bad] + obs[bad + 1 :])
    _assert_close(res.x, res.covariance, clean.x, clean.covariance)
    # without the gate the outlier goes in
    ungated = ExtendedKalmanFilter(prop, gate_probability=None)
    assert not ungated.run(0.0, x0, p0, obs[:bad] + [outlier]).records[-1].edited


def test_malformed_measurements_stop_with_a_named_error():
    x0, p0, prop, obs = _problem()
    model = PositionMeasurement(6, sigma_m=10.0, name="pos_camera")
    ekf = ExtendedKalmanFilter(prop)
    with pytest.raises(ValueError, match="pos_camera.*not finite"):
        ekf.run(0.0, x0, p0, [Observation(60.0, np.array([1.0, np.nan, 0.0]), model)])
    with pytest.raises(ValueError, match="pos_camera.*expected 3 values"):
        ekf.run(0.0, x0, p0, [Observation(60.0, np.zeros(2), model)])
    z = obs[0].z
    with pytest.raises(ValueError, match="pos_camera.*time order"):
        ekf.run(0.0, x0, p0, [Observation(120.0, z, model), Observation(60.0, z, model)])


def test_covariance_check_reports_the_epoch():
    p = np.diag([1.0, -1e-3, 2.0])
    with pytest.raises(CovarianceError, match="t = 42.0 s"):
        checked_cholesky(p, "none", 42.0)
    chol, mended, note = checked_cholesky(p, "floor", 42.0)
    assert note.startswith("floor") and np.all(np.linalg.eigvalsh(mended) > 0)
    _, jittered, note = checked_cholesky(np.array([[1.0, 1.0], [1.0, 1.0 - 1e-9]]), "jitter")
    assert note.startswith("jitter") and np.all(np.linalg.eigvalsh(jittered) > 0)


def test_joseph_form_with_the_optimal_gain_equals_the_short_form():
    rng = np.random.default_rng(4)
    a = rng.standard_normal((5, 5))
    p = a @ a.T + np.eye(5)
    h = rng.standard_normal((2, 5))
    r = np.diag([0.5, 2.0])
    k = p @ h.T @ np.linalg.inv(h @ p @ h.T + r)
    short = (np.eye(5) - k @ h) @ p
    assert np.max(np.abs(joseph_update(p, k, h, r) - short)) < 1e-12 * np.max(np.abs(p))


def test_cramer_rao_names_the_unobservable_states():
    # position-only measurements of a constant-velocity state plus a bias nobody sees
    layout = StateLayout(parameters=(Parameter("clock_bias", "m", 0.0, 5.0),))
    x0 = layout.a_priori_state([1e5, 0.0, 0.0], [1.0, 0.0, 0.0])
    p0 = layout.a_priori_covariance(1e3, 1.0)
    prop = LinearPropagator(constant_velocity_matrix(7))
    model = PositionMeasurement(7, sigma_m=10.0)
    obs = [Observation(k * DT_S, model.predict(0.0, x0), model) for k in range(1, 11)]
    fit = batch_least_squares(0.0, x0, p0, obs, prop)
    crb = cramer_rao_bound(fit.data_information, p0, layout.names)
    assert crb.status == "rank-deficient" and crb.rank == 6
    assert crb.unobservable == ("clock_bias",)
    assert np.isclose(crb.covariance_with_apriori[6, 6], 25.0)
    full = cramer_rao_bound(fit.data_information[:6, :6], names=layout.names[:6])
    assert full.status == "ok" and np.isfinite(full.condition)
    # the batch covariance is the bound with the a priori on this linear problem
    assert np.allclose(fit.covariance, crb.covariance_with_apriori, rtol=1e-10, atol=0.0)


def test_the_iterated_update_is_the_map_estimate_of_one_range():
    # One range to a probe 100 m off a priori (a curved h; the prior's errors correlated,
    # so the update does not move along the line of sight, where the range is linear):
    # the iterated EKF's update is the minimiser of (x - x-)^T P^-1 (x - x-) +
    # (z - h(x))^2 / R (scipy, independent); the plain EKF's one linearisation is not.
    # For a linear h both are the same update.
    from scipy.optimize import minimize

    from relaysim.estimation.observables import RelayRange

    model = RelayRange(probe_index=6, sigma_m=0.3, frame="rotating", omega_rad_s=0.0)
    x_true = np.array([3000.0, 1000.0, -500.0, 0.0, 0.0, 0.0, 40.0, -80.0, 30.0])
    prior = x_true + np.array([30.0, -20.0, 10.0, 0, 0, 0, -100.0, 100.0, -50.0])
    a = np.random.default_rng(4).normal(size=(9, 9)) * np.array(
        [50.0] * 3 + [1e-3] * 3 + [100.0] * 3
    )
    p0 = a @ a.T / 9.0 + np.diag([1.0] * 3 + [1e-8] * 3 + [1.0] * 3)
    z = model.predict(0.0, x_true)
    prop = LinearPropagator(np.zeros((9, 9)))
    got = {}
    for iters in (1, 8):
        f = ExtendedKalmanFilter(prop, gate_probability=None, iterations=iters)
        got[iters] = f.run(0.0, prior, p0, [Observation(0.0, z, model)]).x
    info = np.linalg.inv(p0)

    def cost(x):
        return (x - prior) @ info @ (x - prior) + ((z[0] - model.predict(0.0, x)[0]) / 0.3) ** 2

    ref = minimize(cost, got[1], method="BFGS", options={"gtol": 1e-10}).x
    assert cost(got[8]) <= cost(ref) + 1e-9  # at least as low as scipy's minimum
    step = np.array([1e-3] * 3 + [1e-6] * 3 + [1e-3] * 3)
    grad = [(cost(got[8] + e) - cost(got[8] - e)) / 2 for e in np.diag(step)]
    assert np.max(np.abs(grad)) < 1e-6  # stationary: the cost's change over each step
    # one linearisation misses the curvature: measured cost 0.530 against 0.436, 0.65 m
    assert cost(got[1]) > cost(got[8]) + 0.05
    lin = PositionMeasurement(9, sigma_m=10.0)
    one = ExtendedKalmanFilter(prop, iterations=1).run(
        0.0, prior, p0, [Observation(0.0, x_true[:3], lin)]
    )
    many = ExtendedKalmanFilter(prop, iterations=5).run(
        0.0, prior, p0, [Observation(0.0, x_true[:3], lin)]
    )
    np.testing.assert_allclose(many.x, one.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(many.covariance, one.covariance, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="iterations must be >= 1"):
        ExtendedKalmanFilter(prop, iterations=0)
