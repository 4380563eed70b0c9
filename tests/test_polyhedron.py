"""Polyhedron gravity (physics/polyhedron.py) against independent references: the
Laplacian (-4πGρ inside, 0 outside), a cube by Gauss-Legendre quadrature, finite
differences, the meshes' known volumes, and spherical harmonics derived from the mesh."""

from importlib.resources import files
from math import factorial

import numpy as np
import pytest

from relaysim.physics.constants import G_M3_KG_S2
from relaysim.physics.harmonics import SphericalHarmonics, brillouin_radius_m
from relaysim.physics.polyhedron import (
    MeshError,
    Polyhedron,
    polyhedron_coefficients,
    read_mesh,
    tetrahedron_rule,
)

DATA = files("relaysim") / "data" / "gravity"
EROS_GM = 4.46275e5  # m^3/s^2, NEAR (the shared data's README)

CUBE_V = (
    np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]) * 500.0
)  # a 1 km cube
CUBE_F = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
     [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
)  # fmt: skip


@pytest.fixture(scope="module")
def eros_low():
    v, f = read_mesh(DATA / "EROS856Vert1708Fac.txt")
    return Polyhedron.from_gm(v, f, EROS_GM)


@pytest.fixture(scope="module")
def eros_high():
    v, f = read_mesh(DATA / "eros007790.tab")
    return Polyhedron.from_gm(v, f, EROS_GM)


def test_both_mesh_formats_read_with_their_index_base():
    v, f = read_mesh(DATA / "eros007790.tab")  # 0-based
    assert (len(v), len(f)) == (3897, 7790)
    v1, f1 = read_mesh(DATA / "EROS856Vert1708Fac.txt")  # 1-based
    assert (len(v1), len(f1)) == (856, 1708)
    # the shared data's README: about 2,526 km^3 (read 1-based, ~1,846 km^3)
    assert Polyhedron(v, f, 2670.0).volume_m3 / 1e9 == pytest.approx(2526, rel=1e-3)
    assert Polyhedron(v1, f1, 2670.0).volume_m3 / 1e9 == pytest.approx(2526, rel=0.02)
    with pytest.raises(MeshError, match="not base 1"):
        read_mesh(DATA / "eros007790.tab", index_base=1)


def _write_mesh(path, v, f, base=1):
    lines = [f"{len(v)} {len(f)}"] + [" ".join(repr(float(c) / 1e3) for c in p) for p in v]
    lines += [" ".join(str(i + base) for i in tri) for tri in f]
    path.write_text("\n".join(lines))
    return path


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda f: f[1:], "not closed"),
        (lambda f: f[:, ::-1], "inside out"),
        (lambda f: np.vstack([f[:1, ::-1], f[1:]]), "one direction"),
        (lambda f: np.vstack([[[0, 0, 1]], f[1:]]), "repeats a vertex"),
    ],
)
def test_a_bad_mesh_is_refused_naming_the_file(tmp_path, change, match):
    path = _write_mesh(tmp_path / "bad.txt", CUBE_V, change(CUBE_F.copy()))
    with pytest.raises(MeshError, match=match) as err:
        read_mesh(path)
    assert "bad.txt" in str(err.value)


def test_malformed_mesh_files(tmp_path):
    (tmp_path / "a.txt").write_text("8 12\n1 2 3\n")
    with pytest.raises(MeshError, match="the header says 8 vertices"):
        read_mesh(tmp_path / "a.txt")
    (tmp_path / "b.tab").write_text("v 1 2 3\nq 1 2\n")
    with pytest.raises(MeshError, match=r"b.tab:2: not 'v x y z'"):
        read_mesh(tmp_path / "b.tab")
    with pytest.raises(MeshError, match="cannot read"):
        read_mesh(tmp_path / "missing.tab")
    good = _write_mesh(tmp_path / "c.txt", CUBE_V, CUBE_F, base=0)
    v, f = read_mesh(good)  # detected 0-based
    np.testing.assert_array_equal(f, CUBE_F)


def test_laplacian_is_minus_four_pi_g_rho_inside_and_zero_outside(eros_low):
    rho = eros_low.density_kg_m3
    inside = np.array([[0.0, 0.0, 0.0], [5e3, 1e3, 0.0], [-8e3, -1e3, 5e2]])
    outside = np.array([[4e4, 0.0, 0.0], [0.0, 3e4, 0.0], [1e4, 1e4, 2e4]])
    lap_in = np.trace(eros_low.gradient(inside), axis1=1, axis2=2)
    lap_out = np.trace(eros_low.gradient(outside), axis1=1, axis2=2)
    np.testing.assert_allclose(lap_in, -4 * np.pi * G_M3_KG_S2 * rho, rtol=1e-10)
    assert np.max(np.abs(lap_out)) < 1e-12 * 4 * np.pi * G_M3_KG_S2 * rho
    assert eros_low.inside(inside).all() and not eros_low.inside(outside).any()


def test_a_cube_equals_gauss_legendre_quadrature_outside():
    rho = 2000.0
    cube = Polyhedron(CUBE_V, CUBE_F, rho)
    x, w = np.polynomial.legendre.leggauss(40)
    x, w = x * 500.0, w * 500.0
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    W = (w[:, None, None] * w[None, :, None] * w[None, None, :]).ravel()
    src = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)
    for p in ([1500.0, 200.0, -300.0], [900.0, 900.0, 900.0], [0.0, 0.0, 2000.0]):
        d = np.asarray(p) - src
        dist = np.linalg.norm(d, axis=1)
        u_ref = G_M3_KG_S2 * rho * np.sum(W / dist)
        a_ref = -G_M3_KG_S2 * rho * np.sum(W[:, None] * d / dist[:, None] ** 3, axis=0)
        assert cube.potential(np.array([p]))[0] == pytest.approx(u_ref, rel=1e-10)
        got = cube.acceleration(np.array([p]))[0]
        np.testing.assert_allclose(got, a_ref, rtol=1e-9, atol=1e-12 * np.abs(a_ref).max())
    assert cube.mu_m3_s2 == pytest.approx(G_M3_KG_S2 * rho * 1e9, rel=1e-14)


def test_acceleration_and_gradient_equal_central_differences_down_to_the_surface(eros_low):
    pts = np.array([[1.8e4, 0.0, 0.0], [0.0, 9e3, 0.0], [2e3, 3e3, 7.5e3], [3e4, -2e4, 1e4]])
    h = 0.5  # m
    a, g = eros_low.acceleration(pts), eros_low.gradient(pts)
    du = np.stack(
        [
            (eros_low.potential(pts + h * e) - eros_low.potential(pts - h * e)) / (2 * h)
            for e in np.eye(3)
        ],
        1,
    )
    da = np.stack(
        [(eros_low.acceleration(pts + h * e) - eros_low.acceleration(pts - h * e)) / (2 * h)
         for e in np.eye(3)],
        2,
    )  # fmt: skip
    np.testing.assert_allclose(du, a, rtol=1e-7, atol=1e-7 * np.abs(a).max())
    np.testing.assert_allclose(da, g, rtol=1e-6, atol=1e-7 * np.abs(g).max())


def test_the_tetrahedron_rule_is_exact_for_polynomials():
    nodes, w = tetrahedron_rule(9)
    x, y, z = nodes.T
    for a, b, c in ((0, 0, 0), (2, 3, 4), (9, 0, 0), (1, 5, 3)):
        exact = factorial(a) * factorial(b) * factorial(c) / factorial(a + b + c + 3)
        assert np.sum(w * x**a * y**b * z**c) == pytest.approx(exact, rel=1e-12)


def test_harmonics_of_the_eros_mesh_equal_its_own_field_at_35_km(eros_high):
    radius = 16e3
    c, s = polyhedron_coefficients(eros_high, 16, radius)
    assert c[0, 0] == pytest.approx(1.0, rel=1e-13)
    assert brillouin_radius_m(eros_high.vertices) < 18e3 < 35e3
    u = np.random.default_rng(2).normal(size=(60, 3))
    pts = u / np.linalg.norm(u, axis=1)[:, None] * 35e3
    ref = eros_high.acceleration(pts)
    err = {}
    for degree in (4, 8, 16):
        h = SphericalHarmonics(eros_high.mu_m3_s2, radius, c, s, degree=degree)
        d = np.linalg.norm(h.acceleration(pts) - ref, axis=1) / np.linalg.norm(ref, axis=1)
        err[degree] = float(d.max())
    # measured: 7.5e-3, 2.7e-4, 3.3e-7 at degree 4, 8, 16
    assert err[4] > err[8] > err[16]
    assert err[16] <= 1e-6


def test_an_orbit_impacts_the_mesh_not_the_ellipsoid(eros_low):
    from relaysim.physics.body import CATALOGUE
    from relaysim.physics.fields import PolyhedronField
    from relaysim.physics.propagate import propagate

    body = CATALOGUE["eros"]  # 20 x 7 x 7 km: the mesh's long end reaches only ~17.7 km
    field = PolyhedronField(eros_low, body)
    # falling from 30 km, at rest in the inertial frame (rotating-frame velocity -omega x
    # r); the body turns under it: it meets the mesh at ~7.6 km from the centre, well
    # inside the 20 x 7 x 7 km ellipsoid, which would have stopped it earlier
    y0 = np.array([30e3, 0.0, 0.0, 0.0, -body.omega_rad_s * 30e3, 0.0])
    tr = propagate("fall", body, field, y0, 5e5)
    assert tr.status == "impact"
    r_end, v_end = tr.y_nodes[-1, :3], tr.y_nodes[-1, 3:]
    before = tr.position(tr.t_end_s - 0.05)
    after = r_end + 0.05 * v_end  # 5 cm further along (~1 m/s)
    assert not eros_low.inside(before[None])[0] and eros_low.inside(after[None])[0]
    assert body.shape_function(r_end) < 0  # the ellipsoid would have stopped it earlier


def test_jacobi_integral_is_kept_over_ten_orbits_about_a_lumpy_polyhedron(ellipsoid_mesh):
    # a star-shaped lumpy body (an ellipsoid mesh with radii scaled by 0.85-1.15, 320
    # facets: the field is conservative whatever the mesh; a coarse one keeps it fast)
    from relaysim.physics.body import Ellipsoid
    from relaysim.physics.fields import PolyhedronField
    from relaysim.physics.propagate import PropagationSettings, jacobi_integral, propagate

    v, f = ellipsoid_mesh((12e3, 7e3, 6e3), 9, 20)
    v = v * np.random.default_rng(3).uniform(0.85, 1.15, size=(len(v), 1))
    body = Ellipsoid("lumpy", 12e3, 7e3, 6e3, 2500.0, 5.0 * 3600.0)
    field = PolyhedronField(Polyhedron.from_gm(v, f, body.mu_m3_s2), body)
    r0, w = 30e3, body.omega_rad_s
    pos = np.array([r0, 0.0, 0.0])
    v_in = np.sqrt(body.mu_m3_s2 / r0) * np.array([0.0, 0.8, 0.6])  # inclined 37 deg
    state0 = np.concatenate([pos, v_in - np.cross([0.0, 0.0, w], pos)])
    period = 2 * np.pi * np.sqrt(r0**3 / body.mu_m3_s2)
    tr = propagate("o", body, field, state0, 10 * period, PropagationSettings())
    assert tr.status == "ok" and len(f) == 320
    jac = jacobi_integral(tr.y_nodes, field, w)
    assert np.max(np.abs(jac - jac[0])) <= 1e-8 * abs(jac[0])  # measured 6.4e-12


def test_the_one_point_kernel_equals_the_batched_field(eros_low):
    # the integrator's path (compiled when numba is installed) against the numpy blocks,
    # inside, near and far from the surface; the kernel's own Python as well
    from relaysim.physics import polyhedron_kernel

    u = np.random.default_rng(5).normal(size=(60, 3))
    pts = u / np.linalg.norm(u, axis=1)[:, None] * np.linspace(1e3, 60e3, 60)[:, None]
    acc, omega = eros_low.acceleration(pts), eros_low.solid_angle_sum(pts)
    one = np.array([eros_low.acceleration_xyz(*p) for p in pts])
    np.testing.assert_allclose(one, acc, rtol=1e-12, atol=1e-13 * np.abs(acc).max())
    sa = np.array([eros_low.solid_angle_xyz(*p) for p in pts])
    np.testing.assert_allclose(sa, omega, atol=1e-11)
    assert (sa > 2 * np.pi).any() and (sa < 2 * np.pi).any()  # points inside and outside
    p = eros_low
    plain = polyhedron_kernel.field_one(*pts[3], p.vertices, p._edge_ends, p._edge_e,
                                        p._edge_len, p.facets, p._face_f,
                                        G_M3_KG_S2 * p.density_kg_m3, True)  # fmt: skip
    np.testing.assert_allclose(plain[:3], acc[3], rtol=1e-12)
    assert plain[3] == pytest.approx(omega[3], abs=1e-11)
