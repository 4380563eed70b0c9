"""UKF (issue 13): step by step equal to filterpy's UnscentedKalmanFilter with
MerweScaledSigmaPoints on a Keplerian orbit with μ estimated; seed 002's α = 1e-3 warns
(W0 < 0) and the covariance stays positive definite through the recovery."""

import warnings

import numpy as np
import pytest

from relaysim.estimation.models import Observation, PositionMeasurement
from relaysim.estimation.process_noise import WhiteNoiseAcceleration
from relaysim.estimation.propagators import KeplerPropagator
from relaysim.estimation.state import Parameter, StateLayout
from relaysim.estimation.ukf import UnscentedKalmanFilter, merwe_weights

filterpy_kalman = pytest.importorskip("filterpy.kalman")

MU_EROS_M3_S2 = 440_135.0  # seed 002's Eros
RADIUS_M = 100.0e3
DT_S = 600.0


def _kepler_problem(n_steps, seed, extra_parameters=0, q_m2_s3=1e-14):
    """A circular equatorial orbit at 100 km, μ estimated, position measured (σ 10 m)."""
    rng = np.random.default_rng(seed)
    params = [Parameter("mu", "m^3/s^2", MU_EROS_M3_S2, 0.01 * MU_EROS_M3_S2)]
    params += [Parameter(f"p{i}", "-", 0.0, 1.0) for i in range(extra_parameters)]
    layout = StateLayout("inertial", tuple(params))
    v = np.sqrt(MU_EROS_M3_S2 / RADIUS_M)
    x0 = layout.a_priori_state([RADIUS_M, 0.0, 0.0], [0.0, v, 0.0])
    p0 = layout.a_priori_covariance(position_sigma_m=100.0, velocity_sigma_m_s=0.01)
    prop = KeplerPropagator(layout.n, mu_index=layout.index("mu"))
    model = PositionMeasurement(layout.n, sigma_m=10.0)
    truth = x0 + np.sqrt(np.diag(p0)) * rng.standard_normal(layout.n)
    obs, t = [], 0.0
    for k in range(1, n_steps + 1):
        truth = prop.propagate_points(t, k * DT_S, truth[None, :])[0]
        t = k * DT_S
        obs.append(Observation(t, model.simulate(t, truth, rng), model))
    return layout, x0, p0, prop, model, WhiteNoiseAcceleration(q_m2_s3, layout.n), obs


def _filterpy(layout, x0, p0, prop, model):
    """filterpy's own UKF: it draws from (x, P), calls fx point by point, adds Q after the
    transform and redraws from the predicted (x, P) at the end of ``predict``; ``update``
    uses those points and P - K S K^T. Only fx and hx are ours (the same dynamics)."""

    def fx(x, dt, t0_s):
        return prop.propagate_points(t0_s, t0_s + dt, x[None, :])[0]

    points = filterpy_kalman.MerweScaledSigmaPoints(layout.n, alpha=1.0, beta=2.0, kappa=0.0)
    ref = filterpy_kalman.UnscentedKalmanFilter(
        layout.n, 3, DT_S, lambda x: model.predict(0.0, x), fx, points
    )
    ref.x, ref.P, ref.R = x0.copy(), p0.copy(), model.noise_covariance()
    return ref


def _step_errors(ours, ref, obs, qn):
    worst_x = worst_p = 0.0
    t = 0.0
    for ob in obs:
        ref.Q = qn(ob.t_s - t)
        ref.predict(dt=ob.t_s - t, t0_s=t)
        ref.update(ob.z)
        rec = ours.update(ob)
        t = ob.t_s
        sigma = np.sqrt(np.diag(ref.P))
        worst_x = max(worst_x, np.max(np.abs(rec.x - ref.x) / sigma))
        worst_p = max(worst_p, np.max(np.abs(rec.covariance - ref.P) / np.outer(sigma, sigma)))
    return worst_x, worst_p


def test_ukf_matches_filterpy_per_step_on_a_kepler_orbit():
    layout, x0, p0, prop, model, qn, obs = _kepler_problem(30, seed=5)
    ours = UnscentedKalmanFilter(prop, qn, gate_probability=None)
    ours.reset(0.0, x0, p0)
    ref = _filterpy(layout, x0, p0, prop, model)
    worst_x, worst_p = _step_errors(ours, ref, obs, qn)
    # per step, relative to filterpy's sigma (state) and sigma_i sigma_j (covariance);
    # measured 1.1e-11 and 4e-12: filterpy propagates point by point, we in one ODE
    assert worst_x < 1e-9 and worst_p < 1e-9, (worst_x, worst_p)
    # the filter learnt μ: its sigma fell below a third of the a priori's 1 %
    assert ours.P[6, 6] ** 0.5 < 0.35 * p0[6, 6] ** 0.5


def test_weights_of_the_safe_defaults():
    wm, wc, lam = merwe_weights(7)
    assert lam == 0.0 and wm[0] == 0.0 and wc[0] == 2.0
    assert np.isclose(wm.sum(), 1.0) and np.isclose(wc.sum(), 3.0)
    wm, _, _ = merwe_weights(83, alpha=1e-3)
    assert wm[0] == pytest.approx(1.0 - 1.0 / 1e-6, rel=1e-9)  # seed 002: W0 ~ -1e6


def test_seed_002_alpha_warns_and_the_covariance_stays_positive():
    layout, x0, p0, prop, model, qn, obs = _kepler_problem(20, seed=7, extra_parameters=3)
    assert layout.n >= 10
    ukf = UnscentedKalmanFilter(prop, qn, alpha=1e-3, gate_probability=None)
    with pytest.warns(RuntimeWarning, match="W0 = .* < 0"):
        res = ukf.run(0.0, x0, p0, obs)
    assert res.warnings and "W0" in res.warnings[0]
    assert res.status == "ok", res.message
    for rec in res.records:
        assert np.all(np.linalg.eigvalsh(rec.covariance) > 0.0), rec.t_s
    # Here no recovery is needed: the -1/alpha^2 terms of W0 cancel analytically in the
    # unscented covariance (JPJ^T + (beta - alpha^2) m m^T + O(alpha^2)), and with all
    # points in one ODE the cancellation is exact to rounding. The recovery is for
    # what breaks it (next test).
    assert res.n_recovered == 0
    # same estimate as the safe defaults, to well inside the filter's sigma
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        safe = UnscentedKalmanFilter(prop, qn, gate_probability=None).run(0.0, x0, p0, obs)
    assert safe.n_recovered == 0 and safe.warnings == ()
    assert np.max(np.abs(res.x - safe.x) / np.sqrt(np.diag(safe.covariance))) < 0.05


def _indefinite_noise(qn, n):
    """A mis-specified Q: a coupling of two unobserved parameters beyond correlation 1."""

    def q(dt_s):
        out = qn(dt_s)
        out[n - 1, n - 2] = out[n - 2, n - 1] = 1.5
        return out

    return q


@pytest.mark.parametrize("alpha", [1.0, 1e-3])
def test_a_lost_positive_definiteness_is_mended_and_reported(alpha):
    layout, x0, p0, prop, model, qn, obs = _kepler_problem(5, seed=8, extra_parameters=3)
    bad_q = _indefinite_noise(qn, layout.n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = UnscentedKalmanFilter(prop, bad_q, alpha=alpha).run(0.0, x0, p0, obs)
        stopped = UnscentedKalmanFilter(prop, bad_q, alpha=alpha, recovery="none")
        stopped = stopped.run(0.0, x0, p0, obs)
    assert res.status == "ok" and res.n_recovered == len(obs)
    assert res.records[0].recovery.startswith("floor: min eigenvalue")
    for rec in res.records:
        assert np.all(np.linalg.eigvalsh(rec.covariance) > 0.0), rec.t_s
    assert stopped.status == "not-positive-definite" and stopped.records == ()
    assert f"t = {DT_S} s" in stopped.message
