"""The pieces under the filters (issue 13): the state layout, the reference propagators'
state-transition matrices against central differences, the filter registry, and the
EKF, the UKF and the iterated batch fit agreeing on a nonlinear (Kepler, μ estimated) case."""

import numpy as np
import pytest

from relaysim.estimation import FILTERS, make_filter
from relaysim.estimation.information import batch_least_squares
from relaysim.estimation.models import (
    MeasurementModel,
    Observation,
    PositionMeasurement,
    Propagator,
)
from relaysim.estimation.process_noise import WhiteNoiseAcceleration
from relaysim.estimation.propagators import KeplerPropagator, LinearPropagator
from relaysim.estimation.state import Parameter, StateLayout

MU_M3_S2 = 440_135.0


def test_layout_names_indices_and_apriori():
    mu = Parameter("mu", "m^3/s^2", MU_M3_S2, 4400.0)
    bias = Parameter("range_bias", "m", 0.0, 2.0)
    layout = StateLayout("rotating", (mu, bias))
    assert layout.n == 8 and layout.names[6:] == ("mu", "range_bias")
    assert layout.index("range_bias") == 7 and layout.units[6] == "m^3/s^2"
    assert layout.parameter_slice == slice(6, 8)
    x0 = layout.a_priori_state([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    assert np.array_equal(x0, [1, 2, 3, 4, 5, 6, MU_M3_S2, 0.0])
    p0 = layout.a_priori_covariance(10.0, 0.1)
    assert np.allclose(np.diag(p0), [100] * 3 + [0.01] * 3 + [4400.0**2, 4.0])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(name="mu", unit="-", apriori=1.0, sigma=0.0), "'mu'.*sigma"),
        (dict(name="C20", unit="-", apriori=float("nan"), sigma=1.0), "'C20'.*apriori"),
        (dict(name="vx", unit="-", apriori=0.0, sigma=1.0), "'vx'"),
    ],
)
def test_bad_parameters_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Parameter(**kwargs)


def test_bad_layouts_are_refused():
    p = Parameter("mu", "m^3/s^2", 1.0, 1.0)
    with pytest.raises(ValueError, match="appears twice"):
        StateLayout(parameters=(p, p))
    with pytest.raises(ValueError, match="frame 'body'"):
        StateLayout("body")
    with pytest.raises(ValueError, match="unknown state component 'w'"):
        StateLayout().index("w")


def test_reference_implementations_satisfy_the_protocols():
    assert isinstance(PositionMeasurement(6, sigma_m=1.0), MeasurementModel)
    assert isinstance(KeplerPropagator(mu_m3_s2=1.0), Propagator)
    assert isinstance(LinearPropagator(np.zeros((6, 6))), Propagator)
    model = PositionMeasurement(6, sigma_m=1.0)
    assert model.predict(0.0, np.ones((5, 6))).shape == (5, 3)


def test_kepler_stm_equals_central_differences():
    prop = KeplerPropagator(7, mu_index=6)
    v = np.sqrt(MU_M3_S2 / 1e5)
    x = np.array([1e5, 2e3, -1e3, 0.01, v, 0.1 * v, MU_M3_S2])
    x1, phi = prop.propagate(0.0, 20_000.0, x)
    x1_points = prop.propagate_points(0.0, 20_000.0, x[None, :])[0]
    assert np.max(np.abs(x1 - x1_points)[:3]) < 1e-5  # m, two integrations
    steps = np.array([1.0, 1.0, 1.0, 1e-5, 1e-5, 1e-5, 1.0])
    pts = np.concatenate([x + np.diag(steps), x - np.diag(steps)])
    moved = prop.propagate_points(0.0, 20_000.0, pts)
    fd = (moved[:7] - moved[7:]).T / (2.0 * steps)
    scale = np.abs(phi).max(axis=0)
    assert np.max(np.abs(phi - fd) / scale) < 1e-6


def test_filter_registry():
    assert set(FILTERS) == {"ekf", "ukf"}
    prop = LinearPropagator(np.zeros((6, 6)))
    assert make_filter("ukf", prop, alpha=0.5).alpha == 0.5
    with pytest.raises(ValueError, match="unknown filter 'kf'.*'ekf', 'ukf'"):
        make_filter("kf", prop)


def test_ekf_ukf_and_batch_agree_on_a_kepler_orbit_with_mu_estimated():
    rng = np.random.default_rng(21)
    layout = StateLayout(parameters=(Parameter("mu", "m^3/s^2", MU_M3_S2, 0.05 * MU_M3_S2),))
    v = np.sqrt(MU_M3_S2 / 1e5)
    x0 = layout.a_priori_state([1e5, 0.0, 0.0], [0.0, v, 0.0])
    p0 = layout.a_priori_covariance(500.0, 0.05)
    prop = KeplerPropagator(7, mu_index=6)
    model = PositionMeasurement(7, sigma_m=10.0)
    truth = x0 + np.sqrt(np.diag(p0)) * rng.standard_normal(7)
    times = 900.0 * np.arange(1, 41)
    moved = [prop.propagate(0.0, t, truth)[0] for t in times]
    obs = [
        Observation(t, model.simulate(t, x, rng), model) for t, x in zip(times, moved, strict=True)
    ]
    fit = batch_least_squares(0.0, x0, p0, obs, prop)
    assert fit.status == "ok" and fit.iterations >= 2
    x_end, phi = prop.propagate(0.0, times[-1], fit.x)
    sigma = np.sqrt(np.diag(phi @ fit.covariance @ phi.T))
    for name in FILTERS:
        res = make_filter(name, prop, process_noise=WhiteNoiseAcceleration(0.0, 7)).run(
            0.0, x0, p0, obs
        )
        assert res.status == "ok" and res.n_edited == 0
        print(name, np.max(np.abs(res.x - x_end) / sigma))
        assert np.all(np.abs(res.x - x_end) < 0.1 * sigma), (name, (res.x - x_end) / sigma)
        assert np.allclose(np.sqrt(np.diag(res.covariance)), sigma, rtol=0.05), name
        # and the truth lies within 4 sigma
        assert np.all(np.abs(res.x - moved[-1]) < 4.0 * sigma), name
    assert abs(fit.x[6] - truth[6]) < 4.0 * np.sqrt(fit.covariance[6, 6])
