"""Spherical-harmonic gravity (physics/harmonics.py, harmonics_sources.py) against
independent references: finite differences, the degree-2 closed form, the exact
ellipsoid potential (Carlson), pyshtools' own field, and the closed forms of an
ellipsoid's C20 and C22."""

from importlib.resources import files

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE
from relaysim.physics.gravity import gravity_model
from relaysim.physics.harmonics import SphericalHarmonics, brillouin_radius_m, normalisation
from relaysim.physics.harmonics_sources import (
    HarmonicsFileError,
    ellipsoid_coefficients,
    read_harmonics_file,
    unit_ball_rule,
)

VESTA = files("relaysim") / "data" / "gravity" / "VESTA20H.txt"
GASPRA = CATALOGUE["gaspra"]


def _random_field(seed=1, degree=10, radius=1e4, mu=3e5):
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(degree + 1, degree + 1)) * 1e-2
    s = rng.normal(size=(degree + 1, degree + 1)) * 1e-2
    return SphericalHarmonics(mu, radius, c, s), c, s


def _directions(n, seed=0):
    u = np.random.default_rng(seed).normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1)[:, None]


def test_acceleration_and_gradient_equal_central_differences():
    f, _, _ = _random_field()
    r = _directions(20) * np.linspace(1.5e4, 4e4, 20)[:, None]
    a, g = f.acceleration(r), f.gradient(r)
    h = 1e-2  # m: the truncation error (h^2 |U'''|) is ~1e-10 relative here
    du = np.stack(
        [(f.potential(r + h * e) - f.potential(r - h * e)) / (2 * h) for e in np.eye(3)], 1
    )
    da = np.stack(
        [(f.acceleration(r + h * e) - f.acceleration(r - h * e)) / (2 * h) for e in np.eye(3)], 2
    )
    assert np.max(np.abs(du - a)) <= 1e-7 * np.max(np.abs(a))
    assert np.max(np.abs(da - g)) <= 1e-7 * np.max(np.abs(g))
    np.testing.assert_allclose(g, np.swapaxes(g, 1, 2), rtol=0, atol=1e-15 * np.abs(g).max())
    laplacian = np.trace(g, axis1=1, axis2=2)  # 0 outside the masses
    assert np.max(np.abs(laplacian)) <= 1e-12 * np.max(np.abs(g))
    a2, g2 = f.acceleration_and_gradient(r)
    np.testing.assert_allclose(a2, a, rtol=1e-14, atol=0)
    np.testing.assert_allclose(g2, g, rtol=1e-13, atol=1e-16 * np.abs(g).max())


def test_coefficient_partials_equal_central_differences():
    f, c, s = _random_field(seed=3, degree=8)
    r = _directions(10, seed=4) * 2.5e4
    terms = [("C", 2, 0), ("C", 3, 1), ("S", 3, 1), ("C", 8, 8), ("S", 5, 2)]
    got = f.coefficient_partials(r, terms)
    d = 1e-6
    for kind, n, m in terms:
        hi = [c.copy(), s.copy()]
        lo = [c.copy(), s.copy()]
        k = 0 if kind == "C" else 1
        hi[k][n, m] += d
        lo[k][n, m] -= d
        fd = (
            SphericalHarmonics(f.mu_m3_s2, f.radius_m, *hi).acceleration(r)
            - SphericalHarmonics(f.mu_m3_s2, f.radius_m, *lo).acceleration(r)
        ) / (2 * d)
        v = got[(kind, n, m)]
        assert np.max(np.abs(fd - v)) <= 1e-7 * np.max(np.abs(v)), (kind, n, m)
    with pytest.raises(ValueError, match="S2,0"):
        f.coefficient_partials(r, [("S", 2, 0)])
    with pytest.raises(ValueError, match="C9,0"):
        f.coefficient_partials(r, [("C", 9, 0)])


def test_degree_zero_is_a_point_mass_and_degree_two_is_the_c20c22_field():
    r = _directions(30, seed=5) * 3.0 * GASPRA.a_m
    mu, big_r = GASPRA.mu_m3_s2, GASPRA.a_m
    f0 = SphericalHarmonics(mu, big_r, np.zeros((1, 1)), np.zeros((1, 1)))
    point = -mu * r / np.linalg.norm(r, axis=1)[:, None] ** 3
    np.testing.assert_allclose(f0.acceleration(r), point, rtol=1e-14)
    n2 = normalisation(2)
    c = np.zeros((3, 3))
    c[2, 0] = GASPRA.c20r2_m2 / big_r**2 / n2[2, 0]
    c[2, 2] = GASPRA.c22r2_m2 / big_r**2 / n2[2, 2]
    f2 = SphericalHarmonics(mu, big_r, c, np.zeros((3, 3)))
    ref = gravity_model("c20c22", GASPRA)
    np.testing.assert_allclose(f2.acceleration(r), ref.acceleration(r), rtol=1e-13, atol=0)
    np.testing.assert_allclose(f2.potential(r), ref.potential(r), rtol=1e-14)
    np.testing.assert_allclose(f2.gradient(r), ref.gradient(r), rtol=1e-12, atol=1e-25)


def test_no_singularity_at_the_poles():
    f, _, _ = _random_field(seed=7, degree=12)
    pole = np.array([[0.0, 0.0, 2e4], [0.0, 0.0, -2e4]])
    near = pole + np.array([[1e-6, -1e-6, 0.0], [-1e-6, 1e-6, 0.0]])
    a, g = f.acceleration_and_gradient(pole)
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(g))
    step = near - pole  # the field just off the pole is its first-order continuation
    predicted = a + np.einsum("nij,nj->ni", g, step)
    np.testing.assert_allclose(
        f.acceleration(near), predicted, rtol=0, atol=1e-12 * np.abs(a).max()
    )


def test_an_ellipsoids_harmonics_converge_to_its_exact_field_outside_the_brillouin_sphere():
    # the exact potential of a homogeneous ellipsoid (Carlson's integrals) is independent
    # of the expansion; the errors fall with degree, faster farther out
    axes = GASPRA.semi_axes_m
    c, s = ellipsoid_coefficients(axes, 16)
    exact = gravity_model("ellipsoid", GASPRA)
    assert brillouin_radius_m(np.diag(axes)) == pytest.approx(axes[0])
    errors = {}
    for radius in (1.2, 2.0):  # in units of a, the Brillouin radius
        r = _directions(300, seed=11) * radius * axes[0]
        ref = exact.acceleration(r)
        for degree in (4, 8, 16):
            h = SphericalHarmonics(GASPRA.mu_m3_s2, axes[0], c, s, degree=degree)
            d = np.linalg.norm(h.acceleration(r) - ref, axis=1) / np.linalg.norm(ref, axis=1)
            errors[(radius, degree)] = float(d.max())
    for radius in (1.2, 2.0):
        assert errors[(radius, 4)] > errors[(radius, 8)] > errors[(radius, 16)]
    # measured: 1.2a 3.1e-2, 4.1e-3, 8.8e-5; 2a 1.3e-3, 2.3e-5, 8.0e-9 (degree 4, 8, 16)
    assert errors[(1.2, 16)] < 2e-4 and errors[(2.0, 16)] < 2e-8
    assert errors[(2.0, 8)] < errors[(1.2, 8)]


def test_ellipsoid_coefficients_are_the_closed_forms():
    # C20 R^2 = (c^2 - (a^2 + b^2) / 2) / 5, C22 R^2 = (a^2 - b^2) / 20: the body's own
    # closed forms, and nothing at odd degree or order, nor in S
    a, b, c3 = axes = GASPRA.semi_axes_m
    cbar, sbar = ellipsoid_coefficients(axes, 10)
    n2 = normalisation(2)
    assert cbar[2, 0] * n2[2, 0] * a**2 == pytest.approx(
        (c3**2 - 0.5 * (a**2 + b**2)) / 5, rel=1e-13
    )
    assert cbar[2, 2] * n2[2, 2] * a**2 == pytest.approx((a**2 - b**2) / 20, rel=1e-13)
    assert cbar[0, 0] == pytest.approx(1.0, rel=1e-14)
    assert np.max(np.abs(cbar[1::2])) < 1e-15 and np.max(np.abs(cbar[:, 1::2])) < 1e-15
    assert np.max(np.abs(sbar)) < 1e-15
    # a sphere has no field beyond the point mass
    sphere, _ = ellipsoid_coefficients([3e3, 3e3, 3e3], 8)
    assert np.max(np.abs(sphere[1:])) < 1e-15


def test_the_ball_rule_integrates_polynomials_exactly():
    nodes, w = unit_ball_rule(8)
    assert w.sum() == pytest.approx(4 * np.pi / 3, rel=1e-14)
    x, y, z = nodes.T
    # mean of x^4 y^2 z^2 over the ball: Gamma(5/2) Gamma(3/2)^2 / Gamma(11/2) / 11 * 2 / (4 pi / 3)
    from math import gamma, pi

    exact = 2 * gamma(2.5) * gamma(1.5) ** 2 / gamma(5.5) / 11 / (4 * pi / 3)
    assert np.sum(w * x**4 * y**2 * z**2) / w.sum() == pytest.approx(exact, rel=1e-13)


def test_the_vesta_field_is_read_and_equals_pyshtools():
    pysh = pytest.importorskip("pyshtools")
    f = read_harmonics_file(VESTA)
    assert (f.radius_m, f.degree) == (265e3, 20)
    assert f.mu_m3_s2 == pytest.approx(1.7288e10, rel=1e-4)
    assert f.cbar[2, 0] == pytest.approx(-0.0318, abs=1e-4)
    assert f.cbar[2, 2] == pytest.approx(0.0042, abs=1e-4)
    h = SphericalHarmonics(f.mu_m3_s2, f.radius_m, f.cbar, f.sbar)
    cilm = np.array([f.cbar, f.sbar])
    for lat, lon, radius in ((33.0, 47.0, 400e3), (-71.0, 200.0, 300e3), (89.5, 10.0, 500e3)):
        g = pysh.gravmag.MakeGravGridPoint(cilm, f.mu_m3_s2, f.radius_m, radius, lat, lon)
        la, lo = np.radians(lat), np.radians(lon)
        e_r = np.array([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)])
        e_th = np.array([np.sin(la) * np.cos(lo), np.sin(la) * np.sin(lo), -np.cos(la)])
        e_ph = np.array([-np.sin(lo), np.cos(lo), 0.0])
        a = h.acceleration(radius * e_r)
        ours = np.array([a @ e_r, a @ e_th, a @ e_ph])
        assert np.max(np.abs(ours - g)) <= 1e-9 * np.linalg.norm(g)  # [m/s^2]


def _write(path, text):
    path.write_text(text)
    return path


def test_a_csv_of_coefficients_reads_as_the_same_field(tmp_path):
    f = read_harmonics_file(VESTA)
    rows = ["n,m,C,S"] + [
        f"{n},{m},{float(f.cbar[n, m])!r},{float(f.sbar[n, m])!r}"
        for n in range(6)
        for m in range(n + 1)
    ]
    g = read_harmonics_file(_write(tmp_path / "v.csv", "\n".join(rows)), f.radius_m, f.mu_m3_s2)
    assert g.degree == 5
    np.testing.assert_array_equal(g.cbar, f.cbar[:6, :6])
    with pytest.raises(HarmonicsFileError, match="give both"):
        read_harmonics_file(tmp_path / "v.csv")


@pytest.mark.parametrize(
    "text, match",
    [
        ("", "empty"),
        ("hello, world\n", "neither"),
        ("265000.0, 1.7e10, 0, 2, 2, 1, 0, 0\n2, 0, x, 0, 0, 0\n", r":2: not 'n, m"),
        ("265000.0, 1.7e10, 0, 2, 2, 1, 0, 0\n3, 0, 0.1, 0, 0, 0\n", "beyond the header"),
        ("265000.0, 1.7e10, 0, 2, 2, 1, 0, 0\n2, 3, 0.1, 0, 0, 0\n", "need 0 <= m <= n"),
        ("265000.0, 1.7e10, 0, 2, 2, 1, 0, 0\n2, 0, 0.1, 0\n2, 0, 0.1, 0\n", "given twice"),
        ("265000.0, 1.7e10, 0, 2, 2, 0, 0, 0\n", "normalisation flag 0"),
        ("-5, 1.7e10, 0, 2, 2, 1, 0, 0\n", "must be > 0"),
        ("265000.0, 1.7e10, 0, 2, 2, 1, 0, 0\n2, 0, nan, 0\n", "finite"),
    ],
)
def test_a_bad_coefficient_file_names_itself_and_the_line(tmp_path, text, match):
    path = _write(tmp_path / "bad.txt", text)
    with pytest.raises(HarmonicsFileError, match=match) as err:
        read_harmonics_file(path)
    assert "bad.txt" in str(err.value)
    with pytest.raises(HarmonicsFileError, match="cannot read"):
        read_harmonics_file(tmp_path / "missing.txt")


def test_a_degree_above_the_coefficients_is_refused():
    f = read_harmonics_file(VESTA)
    with pytest.raises(ValueError, match="degree 21 is above"):
        SphericalHarmonics(f.mu_m3_s2, f.radius_m, f.cbar, f.sbar, degree=21)
    with pytest.raises(ValueError, match="must be > 0"):
        SphericalHarmonics(-1.0, f.radius_m, f.cbar, f.sbar)


def test_mascon_harmonics_converge_to_the_sum_of_point_masses():
    from relaysim.physics.constants import G_M3_KG_S2
    from relaysim.physics.harmonics_sources import mascon_coefficients

    rng = np.random.default_rng(8)
    pos = rng.normal(size=(12, 3)) * np.array([6e3, 3e3, 2e3])
    mass = rng.uniform(1e14, 5e14, 12)
    radius = float(np.max(np.linalg.norm(pos, axis=1)))  # the Brillouin radius
    c, s = mascon_coefficients(pos, mass, 20, radius)
    mu = G_M3_KG_S2 * mass.sum()
    r = _directions(50, seed=9) * 2.5 * radius
    d = r[:, None, :] - pos[None, :, :]
    direct = -G_M3_KG_S2 * np.sum(
        mass[None, :, None] * d / np.linalg.norm(d, axis=2)[..., None] ** 3, 1
    )
    errs = []
    for degree in (4, 10, 20):
        h = SphericalHarmonics(mu, radius, c, s, degree=degree)
        e = np.linalg.norm(h.acceleration(r) - direct, axis=1) / np.linalg.norm(direct, axis=1)
        errs.append(float(e.max()))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-7  # ~(1/2.5)^(n+2)
    with pytest.raises(ValueError, match="masses"):
        mascon_coefficients(pos, -mass, 4, radius)
