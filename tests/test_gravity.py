"""Gravity models against analytic results and each other."""

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.gravity import GRAVITY_MODELS, gravity_model

GASPRA = CATALOGUE["gaspra"]
RNG = np.random.default_rng(7)


def _outside_points(body, n=50, lo=1.2, hi=4.0):
    d = RNG.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return d * body.a_m * RNG.uniform(lo, hi, size=(n, 1))


@pytest.mark.parametrize("name", sorted(GRAVITY_MODELS))
def test_acceleration_is_gradient_of_potential(name):
    g = gravity_model(name, GASPRA)
    r = _outside_points(GASPRA)
    h = 0.1  # m
    fd = np.stack(
        [(g.potential(r + h * e) - g.potential(r - h * e)) / (2 * h) for e in np.eye(3)], 1
    )
    a = g.acceleration(r)
    # central differences at h = 0.1 m near a ~10 km body: truncation ~ h^2 |U'''|/6 ~ 2e-13,
    # round-off ~ 1e-16 |U| / h ~ 1e-13 m/s^2; the bound is 1e-8 of |a| ~ 2e-11 m/s^2
    assert np.max(np.abs(a - fd)) < 1e-8 * np.max(np.abs(a))


@pytest.mark.parametrize("name", sorted(GRAVITY_MODELS))
def test_scalar_fast_path_matches_vectorised(name):
    g = gravity_model(name, GASPRA)
    for r in _outside_points(GASPRA, 5):
        np.testing.assert_allclose(g.acceleration_xyz(*r), g.acceleration(r), rtol=1e-13, atol=0)


def test_ellipsoid_of_a_sphere_is_point_mass():
    sphere = Ellipsoid("ball", 1000.0, 1000.0, 1000.0, 2000.0, 3600.0)
    r = _outside_points(sphere, 30, 1.0001, 10.0)
    ge, gp = gravity_model("ellipsoid", sphere), gravity_model("point", sphere)
    np.testing.assert_allclose(ge.potential(r), gp.potential(r), rtol=1e-13)
    np.testing.assert_allclose(ge.acceleration(r), gp.acceleration(r), rtol=1e-12)


def test_far_field_convergence_orders():
    """ellipsoid - c20c22 falls as r^-5 (degree-4 terms); ellipsoid - point as r^-3."""
    ge, gc, gp = (gravity_model(n, GASPRA) for n in ("ellipsoid", "c20c22", "point"))
    direction = np.array([0.6, 0.5, 0.62]) / np.linalg.norm([0.6, 0.5, 0.62])
    radii = GASPRA.a_m * np.array([20.0, 40.0, 80.0, 160.0])
    r = direction[None, :] * radii[:, None]
    d4 = np.abs(ge.potential(r) - gc.potential(r))
    d2 = np.abs(ge.potential(r) - gp.potential(r))
    slope4 = np.diff(np.log(d4)) / np.diff(np.log(radii))
    slope2 = np.diff(np.log(d2)) / np.diff(np.log(radii))
    np.testing.assert_allclose(slope4, -5.0, atol=0.02)
    np.testing.assert_allclose(slope2, -3.0, atol=0.02)


def test_maccullagh_on_the_axes():
    """MacCullagh: U ~ mu/r + G (A + B + C - 3 I)/(2 r^3); on the x axis I = A.

    For a homogeneous ellipsoid A = M (b^2 + c^2)/5 etc., so on the x axis
    U - mu/r -> mu (2 a^2 - b^2 - c^2)/(10 r^3) (and cyclically), which the c20c22 model and the
    exact ellipsoid must both reproduce at large r.
    """
    a, b, c = GASPRA.semi_axes_m
    mu = GASPRA.mu_m3_s2
    r0 = 50.0 * a
    expected = {
        0: mu * (2 * a**2 - b**2 - c**2) / (10 * r0**3),
        1: mu * (2 * b**2 - a**2 - c**2) / (10 * r0**3),
        2: mu * (2 * c**2 - a**2 - b**2) / (10 * r0**3),
    }
    for name in ("c20c22", "ellipsoid"):
        g = gravity_model(name, GASPRA)
        for axis, want in expected.items():
            r = np.zeros(3)
            r[axis] = r0
            got = g.potential(r) - mu / r0
            # degree-4 remainder ~ (a/r)^2 = 4e-4 of the degree-2 term
            assert got == pytest.approx(want, rel=2e-3), (name, axis)


def test_exact_potential_continuous_across_surface():
    ge = gravity_model("ellipsoid", GASPRA)
    d = np.array([0.3, -0.4, 0.5])
    d /= np.linalg.norm(d)
    s = 1.0 / np.sqrt(np.sum((d / GASPRA.semi_axes_m) ** 2))  # surface radius along d
    u_in = ge.potential(d * s * (1 - 1e-9))
    u_out = ge.potential(d * s * (1 + 1e-9))
    assert abs(u_in - u_out) < 1e-6 * abs(u_out)


def test_unknown_model_lists_valid_names():
    with pytest.raises(KeyError, match="point"):
        gravity_model("spherical", GASPRA)


def test_body_derived_quantities():
    """mu = G rho 4/3 pi abc; C20R^2, C22R^2 of a homogeneous ellipsoid (design.md)."""
    b = CATALOGUE["vesta"]
    assert b.mu_m3_s2 == pytest.approx(6.67430e-11 * 3500 * 4 / 3 * np.pi * 265e3 * 250e3 * 220e3)
    assert b.c20r2_m2 == pytest.approx((2 * 220e3**2 - 265e3**2 - 250e3**2) / 10)
    assert b.c22r2_m2 == pytest.approx((265e3**2 - 250e3**2) / 20)
    with pytest.raises(ValueError, match="a >= b >= c"):
        Ellipsoid("bad", 1.0, 2.0, 3.0, 1.0, 1.0)
