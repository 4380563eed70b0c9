"""Filters on the physics: the DynamicsPropagator against finite differences, seed 002's
filter trade (EKF inertial, UKF rotating) converging on one truth, and NEES that passes
with the right mu and fails with a wrong one."""

import math

import numpy as np
import pytest

from relaysim.estimation.consistency import consistency_check, normalized_squared
from relaysim.estimation.dynamics_propagator import DynamicsPropagator
from relaysim.estimation.ekf import ExtendedKalmanFilter
from relaysim.estimation.models import Observation, PositionMeasurement
from relaysim.estimation.process_noise import WhiteNoiseAcceleration
from relaysim.estimation.propagators import KeplerPropagator
from relaysim.estimation.state import Parameter, StateLayout
from relaysim.experiments.seed002.filter_trade import eros_body, filter_trade, mu_history
from relaysim.physics.dynamics import Dynamics
from relaysim.physics.forces import BodyFixedForce, GravityForce
from relaysim.physics.harmonics import SphericalHarmonics
from relaysim.physics.harmonics_sources import ellipsoid_coefficients

BODY = eros_body()
C, S = ellipsoid_coefficients(BODY.semi_axes_m, 4, BODY.a_m)
FIELD = SphericalHarmonics(BODY.mu_m3_s2, BODY.a_m, C, S, 4, body=BODY)


def _layout(frame):
    return StateLayout(frame, (Parameter("mu", "m^3/s^2", FIELD.mu_m3_s2, 1e3),
                               Parameter("C_2_2", "-", FIELD.cbar[2, 2], 1e-3)))  # fmt: skip


@pytest.mark.parametrize("frame", ["inertial", "rotating"])
def test_the_propagators_phi_equals_central_differences_of_its_points(frame):
    w = BODY.omega_rad_s
    if frame == "inertial":
        dyn = Dynamics([BodyFixedForce(GravityForce(FIELD), w)], 0.0)
    else:
        dyn = Dynamics([GravityForce(FIELD)], w)
    prop = DynamicsPropagator(dyn, _layout(frame), rtol=1e-12)
    x = np.array([30e3, 5e3, 2e3, 0.5, 3.0, 1.0, FIELD.mu_m3_s2 * 1.01, FIELD.cbar[2, 2] * 0.9])
    t0, t1 = 500.0, 2500.0
    x1, phi = prop.propagate(t0, t1, x)
    h = np.array([1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3, 1.0, 1e-5])
    pts = np.vstack([x + np.diag(h), x - np.diag(h), x[None]])
    got = prop.propagate_points(t0, t1, pts)  # the stacked ODE: another code path
    fd = (got[:8] - got[8:16]).T / (2 * h)
    np.testing.assert_allclose(got[16], x1, rtol=0, atol=1e-6)  # metres, m/s
    scale = np.abs(phi).max(axis=1, keepdims=True)
    assert np.max(np.abs(fd - phi) / scale) < 1e-6
    np.testing.assert_array_equal(phi[6:], np.eye(8)[6:])  # parameters are constants


def test_a_frame_that_does_not_match_the_dynamics_is_refused():
    with pytest.raises(ValueError, match="frame is 'rotating'"):
        DynamicsPropagator(Dynamics([GravityForce(FIELD)], 0.0), _layout("rotating"))


def test_seed_002s_filter_trade_both_filters_converge_on_one_truth():
    res = filter_trade(FIELD, BODY, duration_s=3000.0, step_s=20.0)
    for case in (res.ekf, res.ukf):
        assert case.result.status == "ok" and case.result.n_edited == 0
        t, err = case.errors()
        sig = np.array([r.sigma for r in case.result.records])
        # from 100 m and 1 m/s off to within the filter's 3 sigma, metres after 3000 s
        assert np.all(np.abs(err[-1, :6]) <= 3 * sig[-1, :6])
        assert np.linalg.norm(err[-1, :3]) < 10.0 and np.linalg.norm(err[-1, 3:6]) < 0.05
        _, mu_err, mu_sig = mu_history(case)
        assert abs(mu_err[-1]) <= 3 * mu_sig[-1] and mu_sig[-1] < mu_sig[0]
    # the same truth in two frames: the two filters' positions agree within their sigmas
    t, e_ekf = res.ekf.errors()
    _, e_ukf = res.ukf.errors()
    assert np.linalg.norm(e_ekf[-1, :3] - e_ukf[-1, :3]) < 10.0


MU_KEPLER = 4.4e5
R0, V0 = np.array([30e3, 0.0, 0.0]), np.array([0.0, math.sqrt(MU_KEPLER / 30e3), 0.4])
TIMES = 150.0 * np.arange(1, 121)


def _nees_runs(filter_mu, n_runs=30):
    """EKF runs (r, v only) with the filter's mu; the truth's is MU_KEPLER."""
    rng = np.random.default_rng(11)
    p0 = np.diag([50.0**2] * 3 + [0.05**2] * 3)
    truth_prop = KeplerPropagator(6, MU_KEPLER, rtol=1e-12)
    x0 = np.concatenate([R0, V0])
    truths0 = x0 + rng.standard_normal((n_runs, 6)) @ np.linalg.cholesky(p0).T
    truths, t_prev, now = [], 0.0, truths0
    for t in TIMES:
        now = truth_prop.propagate_points(t_prev, t, now)
        truths.append(now)
        t_prev = t
    truths = np.array(truths)  # (T, N, 6)
    model = PositionMeasurement(6, sigma_m=10.0)
    nees = np.empty((n_runs, len(TIMES)))
    for k in range(n_runs):
        obs = [Observation(float(t), truths[i, k, :3] + 10.0 * rng.standard_normal(3), model)
               for i, t in enumerate(TIMES)]  # fmt: skip
        prop = KeplerPropagator(6, filter_mu, rtol=1e-11)
        filt = ExtendedKalmanFilter(prop, WhiteNoiseAcceleration(1e-16), gate_probability=None)
        res = filt.run(0.0, x0, p0, obs)
        x = np.array([r.x for r in res.records])
        cov = np.array([r.covariance for r in res.records])
        nees[k] = normalized_squared(x - truths[:, k], cov)
    return consistency_check(nees, 6)


def test_nees_is_in_band_with_the_true_mu_and_leaves_it_with_a_wrong_one():
    right = _nees_runs(MU_KEPLER)
    assert right.fraction_in_band >= 0.9, right.message  # measured 1.00
    wrong = _nees_runs(MU_KEPLER * 1.002)  # 0.2 % off: 880 m^3/s^2
    assert wrong.fraction_in_band < 0.5, wrong.message  # measured 0.15
