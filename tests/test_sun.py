"""The Sun's tidal pull and radiation pressure (physics/sun.py) against hand values
(seed 002's case at Eros), the tidal approximation, central differences, and the
Keplerian ephemeris' own invariants."""

import math

import numpy as np
import pytest

from relaysim.physics.forces import ForceModel
from relaysim.physics.sun import (
    AU_M,
    MU_SUN_M3_S2,
    SolarRadiationPressure,
    SunEphemeris,
    SunThirdBody,
    sphere_of_influence_m,
)

D_EROS = 218.155e9  # m, seed 002's Sun distance
FIXED = SunEphemeris.fixed(D_EROS, (0.3, -0.8, 0.2))


def test_seed_002_radiation_pressure_by_hand():
    # 1361 W/m^2 at 1 AU, (AU / d)^2 = 0.47024 at Eros: 640 W/m^2, 2.1348e-6 N/m^2 (seed
    # 002 prints 622 W/m^2 and 2.073e-7 N/m^2: a factor 10 low); A/m = 2 m^2 / 1000 kg, Cr 1
    srp = SolarRadiationPressure(SunEphemeris.fixed(D_EROS), 2.0, 1000.0, 1.0)
    a = srp.acceleration(0.0, np.array([[150e3, 0.0, 0.0]]))[0]
    by_hand = 2.0 / 1000.0 * 1361.0 / 299_792_458.0 * (AU_M / (D_EROS - 150e3)) ** 2
    assert a[0] == pytest.approx(-by_hand, rel=1e-12)  # away from the Sun (at +x)
    assert abs(by_hand - 4.2696e-9) < 1e-13
    assert np.all(a[1:] == 0.0)


def test_tidal_pull_is_the_difference_of_direct_pulls_and_its_first_order_form():
    sun = SunThirdBody(FIXED)
    s = FIXED.position_m(0.0)
    r = np.array([[150e3, 20e3, -5e3], [0.0, 1.5e6, 0.0]])

    def direct(x):
        d = x - s
        return -MU_SUN_M3_S2 * d / np.linalg.norm(d, axis=-1, keepdims=True) ** 3

    a = sun.acceleration(0.0, r)
    ref = direct(r) - direct(np.zeros(3))  # the asteroid falls towards the Sun too
    np.testing.assert_allclose(a, ref, rtol=1e-6)  # (the subtraction loses digits)
    u = s / np.linalg.norm(s)
    first = MU_SUN_M3_S2 / np.linalg.norm(s) ** 3 * (3.0 * (r @ u)[:, None] * u - r)
    np.testing.assert_allclose(a, first, rtol=3e-5)  # error ~ |r| / d


SUN_FORCES = [
    lambda: SunThirdBody(FIXED, omega_rad_s=3.3244e-4),
    lambda: SolarRadiationPressure(FIXED, 13.0, 1005.0, 1.5),
]


@pytest.mark.parametrize("make", SUN_FORCES)
def test_gradients_equal_central_differences(make):
    f = make()
    assert isinstance(f, ForceModel)
    r = np.array([[150e3, 20e3, -5e3], [-3e5, 1e5, 4e5]])
    g = f.gradient(1234.0, r)
    h = 1e4  # m: (h / d)^2 ~ 2e-15, and above the rounding of the tidal difference
    fd = np.stack(
        [(f.acceleration(1234.0, r + h * e) - f.acceleration(1234.0, r - h * e)) / (2 * h)
         for e in np.eye(3)],
        2,
    )  # fmt: skip
    np.testing.assert_allclose(fd, g, rtol=1e-7, atol=1e-7 * np.abs(g).max())
    x, y, z = r[0]
    assert f.acceleration_xyz(1234.0, x, y, z) == pytest.approx(tuple(f.acceleration(1234.0, r)[0]))


def test_partials_are_the_scales():
    r = np.array([[150e3, 0.0, 0.0]])
    sun = SunThirdBody(FIXED)
    got = sun.partials(0.0, r, ("sun_scale",))["sun_scale"]
    np.testing.assert_array_equal(got, sun.acceleration(0.0, r))
    srp = SolarRadiationPressure(FIXED, 13.0, 1005.0, 1.5)
    d = srp.partials(0.0, r, ("srp_scale",))["srp_scale"]
    np.testing.assert_allclose(d * 1.5, srp.acceleration(0.0, r), rtol=1e-15)
    with pytest.raises(ValueError, match="no parameter mu"):
        srp.partials(0.0, r, ("mu",))


def test_the_body_shadows_radiation_pressure():
    srp = SolarRadiationPressure(SunEphemeris.fixed(D_EROS), 2.0, 1000.0, 1.0, shadow_radius_m=8e3)
    r = np.array([[-20e3, 0.0, 0.0], [-20e3, 9e3, 0.0], [20e3, 0.0, 0.0]])
    a = srp.acceleration(0.0, r)
    assert np.all(a[0] == 0.0)  # behind the body
    assert np.linalg.norm(a[1]) > 0 and np.linalg.norm(a[2]) > 0  # beside it, in front


def test_keplerian_ephemeris_keeps_its_orbit():
    # Nereus-like: a 1.49 AU, e 0.36, i 1.4 deg (seed 001 Table 1; the angles assumed)
    eph = SunEphemeris(1.49 * AU_M, 0.36, math.radians(1.4), 0.5, 1.1, 0.0)
    period = 2 * math.pi * math.sqrt(eph.a_m**3 / MU_SUN_M3_S2)
    t = np.linspace(0.0, period, 400)
    s = eph.position_m(t)
    d = np.linalg.norm(s, axis=1)
    assert d[0] == pytest.approx(eph.a_m * (1 - eph.e), rel=1e-12)  # perihelion at M0 = 0
    assert d.max() == pytest.approx(eph.a_m * (1 + eph.e), rel=1e-4)
    np.testing.assert_allclose(s[-1], s[0], rtol=0, atol=1e-6 * eph.a_m)  # one period
    h = 10.0  # s: vis-viva from the ephemeris' own velocity
    v = (eph.position_m(t[1:-1] + h) - eph.position_m(t[1:-1] - h)) / (2 * h)
    vis_viva = MU_SUN_M3_S2 * (2 / d[1:-1] - 1 / eph.a_m)
    np.testing.assert_allclose(np.sum(v * v, axis=1), vis_viva, rtol=1e-7)
    rot = eph.in_rotating_frame(t[:50], 3.3244e-4)
    np.testing.assert_allclose(np.linalg.norm(rot, axis=1), d[:50], rtol=1e-14)


def test_sphere_of_influence():
    # Laplace's radius with seed 002's mu = 440,135 m^3/s^2 at 218.155e6 km: 352.4 km
    # (seed 002 prints 366.437 km: 4 % more radius, a mass ratio of 3.66e-15, 10 % above its mu)
    r = sphere_of_influence_m(D_EROS, 440_135.0)
    assert r == pytest.approx(D_EROS * (440_135.0 / MU_SUN_M3_S2) ** 0.4, rel=1e-15)
    assert r / 1e3 == pytest.approx(352.4, abs=0.1)
    sun = SunThirdBody(SunEphemeris.fixed(D_EROS))
    # there, along the Sun line, the tidal pull is 2 mu_sun r / d^3 (to ~ r / d)
    tidal = sun.acceleration(0.0, np.array([[r, 0.0, 0.0]]))[0, 0]
    assert tidal == pytest.approx(2 * MU_SUN_M3_S2 * r / D_EROS**3, rel=1e-5)


def test_earths_ephemeris_from_erfa_in_the_ecliptic_frame():
    from relaysim.physics.sun import JD_J2000, earth_from_body_m, earth_heliocentric_ecliptic_m

    # perihelion early January (0.9833 AU in 2000), aphelion early July (1.0167 AU); in the
    # ecliptic frame Earth stays within ~1e-5 AU of the plane (the frame turn is right)
    days = np.arange(0.0, 366.0, 0.5)
    e = earth_heliocentric_ecliptic_m(JD_J2000 + days)
    d = np.linalg.norm(e, axis=1) / AU_M
    assert d[:300].min() == pytest.approx(0.98333, abs=1e-4) and days[np.argmin(d[:300])] < 10
    assert d.max() == pytest.approx(1.01671, abs=1e-4) and 170 < days[np.argmax(d)] < 195
    assert np.max(np.abs(e[:, 2])) < 1e-5 * AU_M
    v = np.linalg.norm(np.diff(e, axis=0), axis=1) / (0.5 * 86400.0)
    assert np.mean(v) == pytest.approx(29_780.0, rel=2e-3)  # m/s, the mean orbital speed
    # relative to a body on a heliocentric orbit: Earth - body, between the radii' gap and sum
    eph = SunEphemeris(1.49 * AU_M, 0.36, math.radians(1.4), 0.5, 1.1, 0.0)
    t = days[:200] * 86400.0
    rel = earth_from_body_m(t, eph, JD_J2000)
    body = -eph.position_m(t)
    np.testing.assert_allclose(rel, e[:200] - body, rtol=1e-12, atol=1e-3)
    with pytest.raises(ValueError, match="heliocentric orbit"):
        earth_from_body_m(0.0, FIXED, JD_J2000)
