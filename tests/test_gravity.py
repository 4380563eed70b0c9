"""Gravity models against analytic results and each other."""

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE, Ellipsoid, catalogue_body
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


# --- issue 17: the catalogue, body validation, the exact field against quadrature -------

# Seed 003 Table 1 (a, b, c [km], spin period [h], density [g/cm^3]) and seed 001 Table 1
# (Nereus: mean radius 165 m, 1400 kg/m^3; the 15.16 h spin is this catalogue's assumption)
SEED_TABLE = {
    "vesta": (265.0, 250.0, 220.0, 5.3, 3.5),
    "eros": (20.0, 7.0, 7.0, 5.27, 3.2),
    "gaspra": (9.5, 6.0, 5.5, 7.0, 3.5),
    "tempel2": (8.0, 4.25, 4.25, 8.9, 1.0),
    "ida": (28.0, 12.0, 10.5, 4.63, 3.5),
    "nereus": (0.165, 0.165, 0.165, 15.16, 1.4),
}


def test_catalogue_is_the_seed_tables_in_si_units():
    assert sorted(CATALOGUE) == sorted(SEED_TABLE)
    for name, (a_km, b_km, c_km, p_h, rho_g_cm3) in SEED_TABLE.items():
        body = catalogue_body(name)
        assert body is CATALOGUE[name] and body.name == name
        assert body.semi_axes_m.tolist() == pytest.approx([a_km * 1e3, b_km * 1e3, c_km * 1e3])
        assert body.spin_period_s == pytest.approx(p_h * 3600.0)
        assert body.density_kg_m3 == pytest.approx(rho_g_cm3 * 1000.0)


def test_catalogue_rows_are_converted_from_table_units():
    """The catalogue's helper takes the tables' units (km, g/cm^3, h); CATALOGUE itself is
    built at import, so the conversion is also checked on a row of its own."""
    from relaysim.physics.body import _body

    row = _body("rock", 2.5, 1.5, 0.5, 2.25, 1.5)
    assert row == Ellipsoid("rock", 2500.0, 1500.0, 500.0, 2250.0, 5400.0)


def test_unknown_body_lists_the_catalogue():
    with pytest.raises(KeyError) as err:
        catalogue_body("ceres")
    assert err.value.args[0] == (
        "unknown body 'ceres'; valid: eros, gaspra, ida, nereus, tempel2, vesta"
    )


def test_unknown_model_message_lists_every_model():
    with pytest.raises(KeyError) as err:
        gravity_model("j2", GASPRA)
    assert err.value.args[0] == "unknown gravity model 'j2'; valid: c20c22, ellipsoid, point"


@pytest.mark.parametrize(
    "fields, match",
    [
        ((1.0, 1.0, 0.0, 1.0, 1.0), "a >= b >= c > 0"),
        ((1.0, 1.0, -1.0, 1.0, 1.0), "a >= b >= c > 0"),
        ((1.0, 1.0, 1.0, 0.0, 1.0), "density must be > 0"),
        ((1.0, 1.0, 1.0, -2.0, 1.0), "density must be > 0"),
        ((1.0, 1.0, 1.0, 1.0, 0.0), "spin period must be > 0"),
        ((1.0, 1.0, 1.0, 1.0, -3.0), "spin period must be > 0"),
    ],
)
def test_ellipsoid_rejects_non_positive_sizes_naming_the_field(fields, match):
    with pytest.raises(ValueError, match=match):
        Ellipsoid("bad", *fields)


def test_ellipsoid_accepts_any_positive_sizes():
    """A 0.5 m pebble of density 0.5 kg/m^3 spinning every 0.5 s is a valid body (SI units:
    nothing requires a value above 1)."""
    pebble = Ellipsoid("pebble", 0.7, 0.6, 0.5, 0.5, 0.5)
    assert pebble.semi_axes_m.tolist() == [0.7, 0.6, 0.5]
    assert pebble.omega_rad_s == pytest.approx(4.0 * np.pi)


def test_with_overrides_replaces_only_the_given_fields_and_validates():
    base = CATALOGUE["ida"]
    names = ["name", "a_m", "b_m", "c_m", "density_kg_m3", "spin_period_s"]
    new = {
        "name": "ida2",
        "a_m": 3e4,
        "b_m": 2e4,
        "c_m": 1e4,
        "density_kg_m3": 2.0e3,
        "spin_period_s": 1e4,
    }
    for key in names:
        copy = base.with_overrides(**{key: new[key]})
        for other in names:
            want = new[key] if other == key else getattr(base, other)
            assert getattr(copy, other) == want, (key, other)
    assert base.with_overrides() == base
    with pytest.raises(ValueError, match="a >= b >= c"):
        base.with_overrides(c_m=base.a_m * 2)


def test_altitude_is_exact_on_the_axes_for_one_point_and_many():
    a, b, c = GASPRA.semi_axes_m
    for axis, radius in enumerate((a, b, c)):
        for sign in (1.0, -1.0):
            r = np.zeros(3)
            r[axis] = sign * 2.5 * radius
            assert GASPRA.altitude_approx_m(r) == pytest.approx(1.5 * radius, rel=1e-14)
            assert GASPRA.shape_function(r) == pytest.approx(2.5**2 - 1.0, rel=1e-14)
    pts = np.array([[3 * a, 0, 0], [0, -2 * b, 0], [0, 0, 1.5 * c], [0.5 * a, 0, 0]])
    np.testing.assert_allclose(
        GASPRA.altitude_approx_m(pts), [2 * a, b, 0.5 * c, -0.5 * a], rtol=1e-14
    )


def test_altitude_off_axis_is_radial_height_above_the_surface():
    """|r| minus the surface radius along r, the surface point found by brentq."""
    from scipy.optimize import brentq

    d = RNG.normal(size=(20, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    pts = d * RNG.uniform(0.3, 3.0, (20, 1)) * GASPRA.a_m
    radius = [brentq(lambda s, u=u: GASPRA.shape_function(s * u), 1.0, GASPRA.a_m) for u in d]
    want = np.linalg.norm(pts, axis=1) - np.array(radius)
    np.testing.assert_allclose(GASPRA.altitude_approx_m(pts), want, rtol=0, atol=1e-6)
    for p, h in zip(pts[:3], want[:3], strict=True):  # one point (3,) -> a scalar
        assert np.ndim(GASPRA.altitude_approx_m(p)) == 0
        assert GASPRA.altitude_approx_m(p) == pytest.approx(h, abs=1e-6)


@pytest.mark.parametrize("name", sorted(GRAVITY_MODELS))
def test_shapes_of_one_point_and_of_many(name):
    g = gravity_model(name, GASPRA)
    assert g.body is GASPRA and g.mu_m3_s2 == GASPRA.mu_m3_s2
    r = _outside_points(GASPRA, 4)
    u, a = g.potential(r), g.acceleration(r)
    assert u.shape == (4,) and a.shape == (4, 3)
    for k in range(4):
        assert np.ndim(g.potential(r[k])) == 0 and g.acceleration(r[k]).shape == (3,)
        assert g.potential(r[k]) == pytest.approx(u[k], rel=1e-15)
        np.testing.assert_allclose(g.acceleration(r[k]), a[k], rtol=1e-15)
        xyz = g.acceleration_xyz(*r[k].tolist())  # floats in (as the propagator gives them)
        assert all(type(v) is float for v in xyz)  # plain floats out


@pytest.mark.parametrize("name", sorted(GRAVITY_MODELS))
def test_integer_positions_act_as_their_float_values(name):
    """int32 positions ~60 km from Gaspra: their squares exceed 2^31, so the models must
    work in floats, not in the input's integer type."""
    g = gravity_model(name, GASPRA)
    r = np.array([[60000, -45000, 52000], [-70000, 30000, -41000]], dtype=np.int32)
    np.testing.assert_allclose(g.potential(r), g.potential(r.astype(float)), rtol=1e-15)
    np.testing.assert_allclose(g.acceleration(r), g.acceleration(r.astype(float)), rtol=1e-15)
    np.testing.assert_allclose(g.potential(r[0]), g.potential(r[0].astype(float)), rtol=1e-15)
    np.testing.assert_allclose(g.acceleration(r[0]), g.acceleration(r[0].astype(float)), rtol=1e-15)


def _quadrature_field(body, r):
    """Potential and attraction of a homogeneous ellipsoid by numerical quadrature
    (Kellogg, Foundations of Potential Theory, ch. VII; MacMillan, The Theory of the
    Potential, sec. 89): with Delta(u) = sqrt((a^2 + u)(b^2 + u)(c^2 + u)),

        U = (3 mu / 4) int_lam^inf (1 - sum x_i^2 / (a_i^2 + u)) du / Delta(u),
        dU/dx_i = -(3 mu / 2) x_i int_lam^inf du / ((a_i^2 + u) Delta(u)),

    lam = 0 inside, else the root of sum x_i^2 / (a_i^2 + lam) = 1 (brentq here)."""
    from scipy.integrate import quad
    from scipy.optimize import brentq

    ax2 = body.semi_axes_m**2
    mu = body.mu_m3_s2
    x2 = np.asarray(r, dtype=float) ** 2
    if np.sum(x2 / ax2) <= 1.0:
        lam = 0.0
    else:
        lam = brentq(lambda s: np.sum(x2 / (ax2 + s)) - 1.0, 0.0, np.sum(x2), xtol=1e-14 * ax2[0])

    def delta(u):
        return np.sqrt(np.prod(ax2 + u))

    big = ax2[0] + lam

    def q(f):  # int_lam^inf f(u) du with u = lam + big (1/s^2 - 1), s in (0, 1]: smooth
        def g(s):
            return f(lam + big * (1.0 / s**2 - 1.0)) * 2.0 * big / s**3 if s > 0 else 0.0

        return quad(g, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, limit=200)[0]

    u_pot = 0.75 * mu * q(lambda u: (1.0 - np.sum(x2 / (ax2 + u))) / delta(u))
    acc = [-1.5 * mu * r[i] * q(lambda u, i=i: 1.0 / ((ax2[i] + u) * delta(u))) for i in range(3)]
    return u_pot, np.array(acc), lam


@pytest.mark.parametrize(
    "body",
    [CATALOGUE["eros"], Ellipsoid("pebble", 0.7, 0.6, 0.5, 2000.0, 100.0)],
    ids=["eros", "pebble"],
)
def test_exact_ellipsoid_field_matches_quadrature_inside_and_outside(body):
    """One batch mixing interior points (lam = 0) and exterior ones (lam > 0), against an
    independent quadrature of the ellipsoid's potential, and the confocal lambda against
    brentq. Eros is elongated (20 x 7 x 7 km); the 0.7 m pebble checks that nothing assumes
    sizes above 1 m. Tolerances: quadrature to ~1e-12 relative, brentq to 1e-14 a^2."""
    a = body.semi_axes_m
    scaled = np.array(
        [
            [0.01, 0.0, -0.02],  # near the centre
            [0.3, -0.2, 0.5],  # inside: the sums of squares below 1
            [-0.6, 0.5, 0.1],
            [0.95, 0.0, 0.0],
            [1.02, 0.0, 0.0],  # just outside, on the long axis
            [0.2, 0.9, 0.6],  # outside
            [0.9, 0.5, 0.0],  # just outside, off the axes: |r|^2 - b^2 is right of the
            [0.7, 0.0, 0.75],  # root, where Newton would overshoot below -c^2
            [0.95, 0.3, 0.2],
            [1.5, -1.0, 0.8],
            [-3.0, 2.0, 4.0],
        ]
    )
    r = scaled * a
    g = gravity_model("ellipsoid", body)
    u, acc = g.potential(r), g.acceleration(r)
    lam = g.confocal_lambda(r)
    for k, rk in enumerate(r):
        u_ref, a_ref, lam_ref = _quadrature_field(body, rk)
        assert u[k] == pytest.approx(u_ref, rel=1e-10), k
        np.testing.assert_allclose(acc[k], a_ref, rtol=1e-9, atol=1e-12 * np.abs(a_ref).max())
        assert lam[k] == pytest.approx(lam_ref, rel=1e-9, abs=1e-12 * a[0] ** 2), k
    assert np.all(lam[:4] == 0.0) and np.all(lam[4:] > 0.0)


@pytest.mark.parametrize("model", ["point", "c20c22", "ellipsoid"])
def test_the_one_point_gradient_equals_the_numpy_gradient(model):
    # gradient_xyz (plain floats for c20c22; the numpy path with one point otherwise)
    # against gradient() on many points, and symmetric with trace 0 outside the body
    field = gravity_model(model, GASPRA)
    u = np.random.default_rng(8).normal(size=(30, 3))
    pts = u / np.linalg.norm(u, axis=1)[:, None] * np.linspace(1.5, 20.0, 30)[:, None] * 9.5e3
    ref = field.gradient(pts)
    one = np.array([field.gradient_xyz(*p) for p in pts]).reshape(-1, 3, 3)
    np.testing.assert_allclose(one, ref, rtol=1e-12, atol=1e-15 * np.abs(ref).max())
    np.testing.assert_allclose(one, np.swapaxes(one, 1, 2), rtol=0, atol=1e-15 * np.abs(ref).max())
    assert np.abs(np.trace(one, axis1=1, axis2=2)).max() < 1e-12 * np.abs(ref).max()
