"""Propagation: the Jacobi integral, impact/escape statuses, frames, the two-body period."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import (
    INTEGRATORS,
    PropagationSettings,
    jacobi_integral,
    normalized_to_si,
    osculating_period_s,
    propagate,
)
from relaysim.physics.trajectory import body_to_inertial, inertial_to_body

GASPRA = CATALOGUE["gaspra"]
VESTA = CATALOGUE["vesta"]


@pytest.mark.parametrize("model", ["c20c22", "ellipsoid"])
def test_jacobi_integral_conserved_over_many_orbits(model):
    g = gravity_model(model, GASPRA)
    y0 = normalized_to_si([0.0, 1.25, 0.0, 2.95, 0.0, 1.65], GASPRA)
    n_orbits = 100 if model == "c20c22" else 10
    tr = propagate("relay", GASPRA, g, y0, n_orbits * osculating_period_s(y0, GASPRA))
    assert tr.status == "ok"
    j = jacobi_integral(tr.y_nodes, g, GASPRA.omega_rad_s)
    assert np.max(np.abs(j - j[0])) / abs(j[0]) < 1e-7


def test_point_mass_kepler_orbit_closes_in_inertial_frame():
    """Point mass: the inertial orbit is a Kepler ellipse; after one period it returns."""
    g = gravity_model("point", GASPRA)
    r = 2.5 * GASPRA.a_m
    v = math.sqrt(GASPRA.mu_m3_s2 / r)
    y0 = inertial_to_body(np.array([0.0, r, 0.0, -0.9 * v, 0.0, 0.3 * v]), 0.0, GASPRA.omega_rad_s)
    period = osculating_period_s(y0, GASPRA)
    tr = propagate("k", GASPRA, g, y0, period)
    s0 = tr.state_inertial(0.0)
    s1 = tr.state_inertial(period)
    assert np.linalg.norm(s1[:3] - s0[:3]) < 1e-3  # m, on a ~20 km orbit
    assert np.linalg.norm(s1[3:] - s0[3:]) < 1e-6  # m/s


def test_frames_round_trip():
    rng = np.random.default_rng(3)
    s = rng.normal(size=(20, 6)) * 1e4
    t = rng.uniform(0, 1e5, 20)
    back = inertial_to_body(body_to_inertial(s, t, GASPRA.omega_rad_s), t, GASPRA.omega_rad_s)
    np.testing.assert_allclose(back, s, rtol=0, atol=1e-8)


def test_impact_is_a_result_with_its_time():
    """Vesta with [0, 1.5, 0, 3, 0, 1.0] falls onto the surface."""
    g = gravity_model("c20c22", VESTA)
    y0 = normalized_to_si([0.0, 1.5, 0.0, 3.0, 0.0, 1.0], VESTA)
    tr = propagate("relay", VESTA, g, y0, 30 * 86400.0)
    assert tr.status == "impact"
    assert 0.0 < tr.t_end_s < 30 * 86400.0
    r_end = tr.position(tr.t_end_s)
    assert abs(VESTA.shape_function(r_end)) < 1e-8
    assert f"{tr.t_end_s:.3f}" in tr.message


def test_start_inside_body_is_impact_at_zero():
    g = gravity_model("c20c22", VESTA)
    tr = propagate("x", VESTA, g, normalized_to_si([0, 0.5, 0, 1, 0, 0], VESTA), 1000.0)
    assert tr.status == "impact" and tr.t_end_s == 0.0


def test_escape_is_a_result():
    ball = Ellipsoid("ball", 1000.0, 1000.0, 1000.0, 2000.0, 1e6)
    g = gravity_model("point", ball)
    v_esc = math.sqrt(2 * ball.mu_m3_s2 / 2000.0)
    y0 = np.array([2000.0, 0, 0, 0, 3 * v_esc, 0])
    tr = propagate("x", ball, g, y0, 1e9)
    assert tr.status == "escape"
    assert np.linalg.norm(tr.position(tr.t_end_s)) == pytest.approx(200 * 1000.0, rel=1e-9)


def test_osculating_period_matches_circular_orbit():
    """Circular inertial orbit of radius r about a point mass: T = 2 pi sqrt(r^3/mu)."""
    r = 3 * GASPRA.a_m
    v = math.sqrt(GASPRA.mu_m3_s2 / r)
    w = GASPRA.omega_rad_s
    y_rot = np.array([r, 0, 0, 0, v - w * r, 0])  # inertial velocity v along +y at t=0
    assert osculating_period_s(y_rot, GASPRA) == pytest.approx(
        2 * math.pi * math.sqrt(r**3 / GASPRA.mu_m3_s2), rel=1e-12
    )
    with pytest.raises(ValueError, match="unbound"):
        osculating_period_s(np.array([r, 0, 0, 0, 2 * v, 0]), GASPRA)


@pytest.mark.parametrize(
    "body_name, state_n, n_orbits, max_nfev_per_orbit",
    [
        ("gaspra", [0.0, 1.25, 0.0, 2.95, 0.0, 1.65], 10, 1500),
        ("vesta", [0.0, 1.5, 0.0, 3.0, 0.0, 1.35], 10, 1500),
        # Tempel 2's osculating "orbit" is ~24 spins and ~20 close passes long
        ("tempel2", [1.35, 0.0, 0.0, 0.0, -3.0, 0.35], 3, 12000),
    ],
)
def test_integrators_agree(body_name, state_n, n_orbits, max_nfev_per_orbit):
    """Every integrator of the registry against the others: Fortran DOP853 + quintic Hermite
    vs solve_ivp DOP853 + its own dense output, at 2000 random times, to 1e-7 a."""
    body = CATALOGUE[body_name]
    g = gravity_model("c20c22", body)
    y0 = normalized_to_si(state_n, body)
    dur = n_orbits * osculating_period_s(y0, body)
    runs = {m: propagate("x", body, g, y0, dur, PropagationSettings(method=m)) for m in INTEGRATORS}
    t = np.random.default_rng(1).uniform(0.0, dur, 2000)
    ref = runs.pop("dop853-dense")
    for method, tr in runs.items():
        err = np.linalg.norm(tr.position(t) - ref.position(t), axis=1)
        assert err.max() < 1e-7 * body.a_m, method
        assert tr.nfev < max_nfev_per_orbit * n_orbits  # right-hand side evaluations


def test_integrators_agree_on_impact_time():
    g = gravity_model("c20c22", VESTA)
    y0 = normalized_to_si([0.0, 1.5, 0.0, 3.0, 0.0, 1.0], VESTA)
    t = [
        propagate("x", VESTA, g, y0, 30 * 86400.0, PropagationSettings(method=m)).t_end_s
        for m in INTEGRATORS
    ]
    assert max(t) - min(t) < 1e-3  # s


def test_unknown_integrator_lists_valid():
    with pytest.raises(KeyError, match="dop853-dense"):
        propagate("x", GASPRA, gravity_model("point", GASPRA), np.array([2e4, 0, 0, 0, 1, 0]),
                  10.0, PropagationSettings(method="rk4"))  # fmt: skip


def _rz(angle_rad):
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("method", sorted(INTEGRATORS))
@pytest.mark.parametrize(
    "body_name, state_n",
    [
        ("gaspra", [0.0, 1.25, 0.0, 2.95, 0.0, 1.65]),  # scenarios/gaspra.toml
        ("vesta", [0.0, 1.8, 1.2, 3.5, 0.0, -0.85]),  # scenarios/vesta2.toml
    ],
)
def test_rotating_frame_matches_an_inertial_propagation(body_name, state_n, method):
    """Coriolis-sensitive: the Jacobi integral cannot see the sign of the Coriolis term (it
    does no work), an inertial propagation can. Independent reference: r'' = Rz(wt)
    a_body(Rz(-wt) r) integrated in the inertial frame by scipy's solve_ivp (no rotating
    terms at all), mapped back to the body frame by an explicit rotation matrix, compared
    at the propagator's own nodes over 3 orbits of the c20c22 field.

    Tolerance: each accepted DOP853 step commits a local error <= rtol |y| (atol is
    1e-12 a, negligible); over N steps the global error is at most their sum, so the two
    runs differ by <= (N rtol + N_ref rtol_ref) r_max. Measured: ~1/10 of that. A flipped
    Coriolis sign is off by ~a within one orbit."""
    body = CATALOGUE[body_name]
    g = gravity_model("c20c22", body)
    w = body.omega_rad_s
    y0 = normalized_to_si(state_n, body)
    duration = 3 * osculating_period_s(y0, body)
    settings = PropagationSettings(method=method)
    tr = propagate("x", body, g, y0, duration, settings)
    assert tr.status == "ok"

    def inertial_rhs(t, s):
        rot = _rz(w * t)
        return np.concatenate([s[3:], rot @ g.acceleration(rot.T @ s[:3])])

    rtol_ref = 1e-12
    s0 = np.concatenate([y0[:3], y0[3:] + np.cross([0.0, 0.0, w], y0[:3])])  # v_I = v + w x r
    atol_ref = rtol_ref * np.array([body.a_m] * 3 + [body.a_m * w] * 3)
    ref = solve_ivp(inertial_rhs, (0.0, duration), s0, method="DOP853", rtol=rtol_ref,
                    atol=atol_ref, dense_output=True)  # fmt: skip
    assert ref.success
    t = tr.t_nodes_s
    r_ref = np.array([_rz(-w * ti) @ ref.sol(ti)[:3] for ti in t])
    err = np.linalg.norm(tr.y_nodes[:, :3] - r_ref, axis=1)
    r_max = np.linalg.norm(r_ref, axis=1).max()
    bound = (t.size * settings.rtol + ref.t.size * rtol_ref) * r_max
    assert err.max() < bound, (err.max(), bound)
