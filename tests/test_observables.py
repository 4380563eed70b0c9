"""Measurement models (issue 13, item 2): Jacobians, vectorisation, light time, geometry.

Jacobians are compared with central finite differences column by column, relative to
each column's largest entry. The DSN checks run twice: on a test geometry (Earth 2e7 m
from the body on a straight line, ``earth_m``), where round-off is far below 1e-7, and on
the real ephemeris (Earth ~0.5 AU away), where a double resolves ~1e-5 m of a 1e11 m
range, so the Doppler's position columns (~1e-7 s^-1) have a looser, stated tolerance.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from relaysim.estimation.dsn import Ddor, DsnDoppler, DsnRange
from relaysim.estimation.dsn_geometry import DSN_SITES, DsnGeometry
from relaysim.estimation.observables import (
    OBSERVABLES,
    OpticalAngles,
    PositionObservable,
    RelayRange,
    make_observable,
)
from relaysim.physics.constants import C_M_S
from relaysim.physics.registry import UnknownNameError
from relaysim.physics.sun import AU_M, SunEphemeris, earth_from_body_m

OMEGA = 2.0 * math.pi / (5.27 * 3600.0)  # Eros-like spin [rad/s]
EPOCH_JD = 2460057.5  # 2023-04-23 00:00 TDB (seed 001's OIM)
NEREUS = SunEphemeris(
    a_m=1.489 * AU_M,
    e=0.36,
    i_rad=math.radians(1.432),
    raan_rad=math.radians(314.4),
    argp_rad=math.radians(158.1),
    m0_rad=math.radians(40.0),
)
E0, VE = np.array([1.2e7, -1.5e7, 2.0e6]), np.array([3.0e3, 4.0e3, -5.0e2])


def near_earth(t):
    """Test geometry: Earth 2e7 m from the body, moving at 5 km/s."""
    return E0 + VE * np.asarray(t)[:, None]


REAL = DsnGeometry(EPOCH_JD, ephemeris=NEREUS)
NEAR = DsnGeometry(EPOCH_JD, earth_m=near_earth)
X = np.array([41_000.0, -23_000.0, 17_000.0, 1.3, 2.1, -0.7, 4.0, 2.0e-6, 5.0e3, -3.0e3, 1.0e3])
T = 3.7e5
STEPS = np.array([1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3, 1.0, 1e-9, 1.0, 1.0, 1.0])


def fd_jacobian(model, t, x, steps):
    """Central finite differences, one column per state component."""
    cols = []
    for j, h in enumerate(steps):
        e = np.zeros_like(x)
        e[j] = h
        cols.append(model.residual(model.predict(t, x + e), model.predict(t, x - e)) / (2 * h))
    return np.column_stack(cols)


def column_error(model, t, x, steps):
    """Largest |J - J_fd| of each column over that column's largest |J| (0 for zero columns)."""
    jac, fd = model.jacobian(t, x), fd_jacobian(model, t, x, steps)
    scale = np.max(np.abs(jac), axis=0)
    err = np.max(np.abs(jac - fd), axis=0)
    assert np.all(err[scale == 0.0] < 1e-12)
    return np.where(scale > 0, err / np.where(scale > 0, scale, 1.0), 0.0)


def local_models(frame):
    return [
        PositionObservable(frame=frame, omega_rad_s=OMEGA),
        PositionObservable(frame=frame, omega_rad_s=OMEGA, measurement_frame="rotating"),
        PositionObservable(frame=frame, omega_rad_s=OMEGA, measurement_frame="inertial"),
        RelayRange(probe_index=8, delay_index=7, bias_index=6, frame=frame, omega_rad_s=OMEGA),
        RelayRange(probe_b_m=[5e3, -3e3, 1e3], frame=frame, omega_rad_s=OMEGA),
        OpticalAngles(frame=frame, omega_rad_s=OMEGA),
    ]


def dsn_models(geometry, frame):
    return [
        DsnRange(geometry, "canberra", frame=frame, omega_rad_s=OMEGA, bias_index=6),
        DsnDoppler(geometry, "madrid", frame=frame, omega_rad_s=OMEGA, bias_index=6),
        Ddor(geometry, ("goldstone", "canberra"), frame=frame, omega_rad_s=OMEGA),
    ]


@pytest.mark.parametrize("frame", ["inertial", "rotating"])
def test_local_jacobians_equal_finite_differences(frame):
    for model in local_models(frame):
        assert np.max(column_error(model, T, X, STEPS)) < 1e-7, model.name


@pytest.mark.parametrize("frame", ["inertial", "rotating"])
def test_dsn_jacobians_equal_finite_differences_on_a_near_geometry(frame):
    steps = np.array([1e3] * 3 + [1.0] * 3 + [1.0] * 5)
    for model in dsn_models(NEAR, frame):  # t small: earth_m gets t + offset as one double
        assert np.max(column_error(model, 2000.0, X, steps)) < 1e-7, model.name


def test_dsn_jacobians_on_the_real_ephemeris():
    steps = np.array([1e6] * 3 + [100.0] * 3 + [1.0] * 5)
    rng_, dop, ddor = dsn_models(REAL, "rotating")
    assert np.max(column_error(rng_, T, X, steps)) < 1e-7
    assert np.max(column_error(ddor, T, X, steps)) < 1e-6
    err = column_error(dop, T, X, steps)
    assert np.max(err[3:]) < 1e-7  # velocity and bias columns
    # position columns (~1e-7 s^-1): a 1e11 m range resolves ~1e-5 m, so the difference
    # quotient over 1e6 m carries ~1e-5 relative noise; as a fraction of the row's
    # largest entry (the velocity columns) the error is < 1e-10
    assert np.max(err[:3]) < 2e-4
    jac = dop.jacobian(T, X)
    fd = fd_jacobian(dop, T, X, steps)
    assert np.max(np.abs(jac - fd)[0, :3]) < 1e-10 * np.max(np.abs(jac))


def test_predict_is_vectorised_over_states():
    rng = np.random.default_rng(1)
    xs = X + rng.normal(size=(5, X.size)) * np.array([1e3] * 3 + [0.1] * 3 + [1, 1e-7] + [10] * 3)
    for model in local_models("rotating") + dsn_models(REAL, "rotating"):
        batch = model.predict(T, xs)
        loop = np.array([model.predict(T, x) for x in xs])
        assert batch.shape == (5, model.dim)
        np.testing.assert_allclose(batch, loop, rtol=1e-15, atol=1e-9, err_msg=model.name)


def test_relay_light_time_agrees_with_the_geometric_range():
    """Midpoint-tagged two-way range = instantaneous geometric range to < 1e-6 m."""
    for frame in ("inertial", "rotating"):
        geo = RelayRange(probe_index=8, delay_index=7, bias_index=6, frame=frame, omega_rad_s=OMEGA)
        lt = RelayRange(
            probe_index=8,
            delay_index=7,
            bias_index=6,
            frame=frame,
            omega_rad_s=OMEGA,
            light_time=True,
        )
        z_geo = geo.predict(T, X)
        assert abs(lt.simulate(T, X, None)[0] - z_geo[0]) < 1e-6
        assert abs(geo.simulate(T, X, None)[0] - z_geo[0]) < 1e-6
        np.testing.assert_allclose(lt.predict(T, X[None, :])[0], z_geo, atol=1e-6)


def test_simulate_without_noise_equals_predict_and_noise_has_sigma():
    for model in local_models("rotating") + dsn_models(REAL, "rotating"):
        np.testing.assert_allclose(model.simulate(T, X, None), model.predict(T, X), atol=1e-6)
    dop = DsnDoppler(REAL)
    rng = np.random.default_rng(7)
    draws = np.array([dop.simulate(T, X, rng)[0] for _ in range(400)]) - dop.predict(T, X)[0]
    assert 0.85e-4 < np.std(draws) < 1.15e-4
    np.testing.assert_allclose(dop.noise_covariance(), [[1e-8]])


def test_station_radius_is_the_wgs84_radius_at_its_latitude():
    a, f = 6378137.0, 1.0 / 298.257223563
    e2 = f * (2.0 - f)
    t = np.array([0.0, 4.3e4, 9.1e6])
    for key, site in DSN_SITES.items():
        phi = math.radians(site.lat_deg)
        n = a / math.sqrt(1.0 - e2 * math.sin(phi) ** 2)
        rho = (n + site.height_m) * math.cos(phi)
        z = (n * (1.0 - e2) + site.height_m) * math.sin(phi)
        dist = np.linalg.norm(REAL.station_m(t, key) - REAL.earth_m(t), axis=1)
        # 0.1 mm: the round-off of subtracting the 1e11 m Earth vector back out
        np.testing.assert_allclose(dist, math.hypot(rho, z), atol=1e-4, err_msg=key)


def test_earth_position_equals_sun_module_within_its_date_resolution():
    t = np.linspace(0.0, 30 * 86400.0, 7)
    diff = REAL.earth_m(t) - earth_from_body_m(t, NEREUS, EPOCH_JD)
    assert np.max(np.linalg.norm(diff, axis=1)) < 3.0  # 5e-5 s of a one-part date x 30 km/s


def test_doppler_is_the_range_difference_over_the_count_time():
    tc = 60.0
    dop, rng_ = DsnDoppler(NEAR, "madrid", count_time_s=tc), DsnRange(NEAR, "madrid")
    x = X[:6].copy()
    step = np.concatenate([x[3:6] * tc / 2, [0.0] * 3])
    fd = (rng_.predict(T + tc / 2, x + step)[0] - rng_.predict(T - tc / 2, x - step)[0]) / tc
    assert abs(dop.predict(T, x)[0] - fd) < 1e-9


def per_leg_range(geometry, station, t, r):
    """Independent solution: each leg's light-time equation by bracketing (brentq)."""

    def f(tau, sign):
        return np.linalg.norm(r - geometry.station_m([t + sign * tau], station)[0]) - C_M_S * tau

    tau0 = np.linalg.norm(r - geometry.station_m([t], station)[0]) / C_M_S
    up = brentq(f, tau0 * 0.99, tau0 * 1.01, args=(-1,), xtol=1e-14, rtol=1e-15)
    down = brentq(f, tau0 * 0.99, tau0 * 1.01, args=(+1,), xtol=1e-14, rtol=1e-15)
    return up, down


def test_two_way_light_time_solves_its_equations_and_matches_a_per_leg_solution():
    r = X[None, :3]
    for station in DSN_SITES:
        up, down = REAL.leg(T, r, station, -1), REAL.leg(T, r, station, +1)
        for leg, sign in ((up, -1), (down, +1)):
            big_r = REAL.station_m(T + sign * leg.tau_s, station)
            assert abs(np.linalg.norm(r - big_r) / C_M_S - leg.tau_s[0]) < 1e-9
        ref_up, ref_down = per_leg_range(REAL, station, T, X[:3])
        z = DsnRange(REAL, station).simulate(T, X, None)[0]
        assert abs(z - 0.5 * C_M_S * (ref_up + ref_down)) < 1e-3
        tc = 60.0
        h = tc / 2
        ref = [
            sum(per_leg_range(REAL, station, T + s * h, X[:3] + s * h * X[3:6])) for s in (1, -1)
        ]
        ref_dop = 0.5 * C_M_S * (ref[0] - ref[1]) / tc
        assert abs(DsnDoppler(REAL, station).simulate(T, X, None)[0] - ref_dop) < 1e-5


def test_optical_angles_of_a_known_geometry_and_wrapping():
    opt = OpticalAngles()
    np.testing.assert_allclose(opt.predict(0.0, [-1e3, 0, 0, 0, 0, 0]), [0.0, 0.0], atol=1e-15)
    lon, lat = opt.predict(0.0, [0.0, -1e3, -1e3, 0, 0, 0])
    assert lon == pytest.approx(math.pi / 2) and lat == pytest.approx(math.pi / 4)
    lon, _ = opt.predict(0.0, [1e3, 1e-3, 0, 0, 0, 0])  # line of sight along -x, just below
    assert lon == pytest.approx(-math.pi, abs=1e-5)
    np.testing.assert_allclose(
        opt.residual([math.pi - 1e-3, 0.1], [-math.pi + 1e-3, 0.1]), [-2e-3, 0.0], atol=1e-12
    )
    rot = OpticalAngles(frame="rotating", omega_rad_s=OMEGA)  # body frame turned by 90 degrees
    t90 = (math.pi / 2) / OMEGA
    np.testing.assert_allclose(rot.predict(t90, [-1e3, 0, 0, 0, 0, 0]), [math.pi / 2, 0.0])


def test_visibility_follows_the_earth_rotation():
    t = np.arange(0.0, 86400.0, 600.0)
    x = X[:6]
    frac = {s: np.mean([DsnRange(REAL, s).visible(tt, x) for tt in t]) for s in DSN_SITES}
    assert all(0.2 < f < 0.8 for f in frac.values()), frac
    ddor = Ddor(REAL, ("goldstone", "madrid"))
    both = np.mean([ddor.visible(tt, x) for tt in t])
    assert both < min(frac["goldstone"], frac["madrid"])
    assert DsnRange(REAL, elevation_mask_deg=90.0).visible(T, np.stack([x, x])).tolist() == [
        False,
        False,
    ]


def test_registry_and_validation():
    assert set(OBSERVABLES) == {
        "position",
        "relay_range",
        "dsn_range",
        "dsn_doppler",
        "ddor",
        "optical",
        "camera",
    }
    assert make_observable("optical", sigma_rad=1e-5).sigma[0] == 1e-5
    assert make_observable("camera", boresight_i=[1.0, 0.0, 0.0]).sigma[0] == 25e-6
    with pytest.raises(UnknownNameError, match="valid: camera, ddor, dsn_doppler"):
        make_observable("lidar")
    with pytest.raises(ValueError, match="exactly one of probe_b_m, probe_index"):
        RelayRange()
    with pytest.raises(ValueError, match="bias_index must be an int >= 6"):
        RelayRange(probe_b_m=[0, 0, 0], bias_index=3)
    with pytest.raises(UnknownNameError, match="DSN station"):
        DsnRange(REAL, "usuda")
    with pytest.raises(ValueError, match="count_time_s"):
        DsnDoppler(REAL, count_time_s=0.0)
    with pytest.raises(ValueError, match="frame"):
        PositionObservable(frame="galactic")
    with pytest.raises(ValueError, match="sigma"):
        PositionObservable(sigma_m=-1.0)
    with pytest.raises(ValueError, match="fixed Sun"):
        DsnGeometry(EPOCH_JD, ephemeris=SunEphemeris.fixed(AU_M))


def test_earth_interpolant_equals_epv00_read_directly():
    """The smooth Earth (Hermite on 1 h nodes) against epv00 at each date (two-part)."""
    import erfa

    from relaysim.physics.sun import equatorial_to_ecliptic

    t = np.linspace(0.0, 10 * 86400.0, 97) + 1234.5
    pvh, _ = erfa.epv00(np.full(t.shape, EPOCH_JD), t / 86400.0)
    ref = equatorial_to_ecliptic(np.asarray(pvh["p"]) * AU_M) + NEREUS.position_m(t)
    err = np.linalg.norm(REAL.earth_m(t) - ref, axis=1)
    assert np.max(err) < 0.01  # epv00 itself jitters by ~3 mm between dates
    v_ref = (REAL.earth_m(t + 1.0) - REAL.earth_m(t - 1.0)) / 2.0
    assert np.max(np.linalg.norm(REAL.earth_velocity_m_s(t) - v_ref, axis=1)) < 1e-4
