"""Propagation: the Jacobi integral, impact/escape statuses, frames, the two-body period."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.gravity import PointMass, gravity_model
from relaysim.physics.propagate import (
    INTEGRATORS,
    PropagationSettings,
    jacobi_integral,
    normalized_to_si,
    osculating_period_s,
    propagate,
)
from relaysim.physics.trajectory import (
    QuinticHermite,
    StackedDop853,
    Trajectory,
    body_to_inertial,
    inertial_to_body,
)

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


# --- issue 17: statuses and messages, cost counts, dense output, orbit statistics -------

BALL = Ellipsoid("ball", 1000.0, 1000.0, 1000.0, 2000.0, 3 * 3600.0)


class _CountingPointMass(PointMass):
    """A point mass that counts the propagator's right-hand side evaluations."""

    calls = 0

    def acceleration_xyz(self, x, y, z):
        self.calls += 1
        return super().acceleration_xyz(x, y, z)


class _FieldWithAnEdge(PointMass):
    """A point mass defined only within 21 km of Gaspra's centre along x (nan beyond), like
    a field model used outside its reference radius: the integrator cannot proceed."""

    def acceleration_xyz(self, x, y, z):
        return super().acceleration_xyz(x, y, z) if x < 2.1e4 else (math.nan,) * 3


@pytest.mark.parametrize(
    "state, status, why",
    [
        ([0.0, 500.0, 0.0, 1.0, 0.0, 0.0], "impact", "initial state is inside or on the body"),
        ([1000.0, 0.0, 0.0, 0.0, 0.1, 0.0], "impact", "initial state is inside or on the body"),
        ([0.0, 0.0, 2e5, 0.0, 0.0, 0.0], "escape", "initial state is outside the escape sphere"),
        ([3e5, 0.0, 0.0, 0.0, 0.0, 0.0], "escape", "initial state is outside the escape sphere"),
    ],
)
def test_a_start_inside_or_beyond_the_escape_sphere_is_a_one_instant_trajectory(state, status, why):
    """(1000, 0, 0) is on the surface (counts as inside); 2e5 m is the escape radius
    200 a exactly (counts as beyond)."""
    y0 = np.array(state)
    tr = propagate("probe-7", BALL, gravity_model("point", BALL), y0, 100.0)
    assert (tr.name, tr.status, tr.message) == ("probe-7", status, why)
    assert tr.omega_rad_s == BALL.omega_rad_s
    assert tr.t0_s == 0.0 and tr.t_end_s == 0.0 and tr.duration_s == 0.0
    assert tr.t_nodes_s.tolist() == [0.0] and tr.y_nodes.tolist() == [state]
    assert tr.interpolant is None and tr.nfev == 0
    assert tr.state(0.0).tolist() == state
    assert tr.state(np.array([0.0, 5.0])).tolist() == [state, state]
    np.testing.assert_allclose(tr.state_inertial(0.0), body_to_inertial(y0, 0.0, BALL.omega_rad_s))


@pytest.mark.parametrize("method", sorted(INTEGRATORS))
def test_a_full_run_reports_ok_its_nodes_and_its_cost(method):
    """nfev is the number of right-hand side evaluations (counted here in the gravity
    model); the nodes start at the initial state and strictly increase to the end."""
    g = _CountingPointMass(GASPRA)
    y0 = np.array([2e4, 0.0, 0.0, 0.0, 1.0, 0.0])
    tr = propagate("relay", GASPRA, g, y0, 3e4, PropagationSettings(method=method))
    assert (tr.name, tr.status, tr.message) == ("relay", "ok", "ran the full duration")
    assert tr.t0_s == 0.0 and tr.t_end_s == 3e4 and tr.omega_rad_s == GASPRA.omega_rad_s
    assert tr.nfev == g.calls > 100
    assert tr.t_nodes_s[0] == 0.0 and tr.t_nodes_s[-1] == 3e4
    assert np.all(np.diff(tr.t_nodes_s) > 0.0)
    assert tr.y_nodes.shape == (tr.t_nodes_s.size, 6)
    assert tr.y_nodes[0].tolist() == y0.tolist()
    np.testing.assert_allclose(tr.state(tr.t_nodes_s), tr.y_nodes, rtol=0, atol=1e-9)
    want = {"dop853": QuinticHermite, "dop853-dense": StackedDop853}[method]
    assert isinstance(tr.interpolant, want)  # the vectorised evaluators, not a fallback


@pytest.mark.filterwarnings("ignore:dop853. step size becomes too small")
@pytest.mark.parametrize("method", sorted(INTEGRATORS))
def test_an_integrator_failure_is_a_status_with_the_integrators_message(method):
    tr = propagate(
        "x",
        GASPRA,
        _FieldWithAnEdge(GASPRA),
        np.array([2e4, 0, 0, 0, 1.0, 0]),
        1e5,
        PropagationSettings(method=method),
    )
    assert tr.status == "failed"
    assert 0.0 < tr.t_end_s < 1e5
    detail = {
        "dop853": "scipy ode/dop853 return code -3",  # Hairer's IDID -3: step size too small
        "dop853-dense": "Required step size is less than spacing between numbers.",
    }[method]
    assert tr.message == f"integrator failed: {detail}"


def _polar_fall_time_s(body, z0_m, v0_m_s):
    """Time to fall from z0 to the pole z = c with downward speed v0 under a point mass:
    on the spin axis the rotating-frame terms vanish, so z'' = -mu/z^2 and
    t = int_c^z0 dz / sqrt(v0^2 + 2 mu (1/z - 1/z0)) (quadrature)."""
    from scipy.integrate import quad

    mu = body.mu_m3_s2
    f = lambda z: 1.0 / math.sqrt(v0_m_s**2 + 2.0 * mu * (1.0 / z - 1.0 / z0_m))  # noqa: E731
    return quad(f, body.c_m, z0_m, epsabs=1e-14, epsrel=1e-13)[0]


@pytest.mark.parametrize("method", sorted(INTEGRATORS))
@pytest.mark.parametrize("v0_m_s", [100.0, 10.0])  # impact within the first 1 or 2 steps
def test_an_impact_in_the_first_steps_is_root_found(method, v0_m_s):
    z0 = GASPRA.c_m + 1.0
    y0 = np.array([0.0, 0.0, z0, 0.0, 0.0, -v0_m_s])
    tr = propagate(
        "x", GASPRA, gravity_model("point", GASPRA), y0, 1e4, PropagationSettings(method=method)
    )
    assert tr.status == "impact"
    assert tr.t_nodes_s.size <= 4
    assert tr.t_end_s == pytest.approx(_polar_fall_time_s(GASPRA, z0, v0_m_s), abs=2e-6)
    assert tr.message == f"met the surface at t = {tr.t_end_s:.3f} s"
    assert abs(GASPRA.shape_function(tr.position(tr.t_end_s))) < 1e-8


@pytest.mark.parametrize("method", sorted(INTEGRATORS))
@pytest.mark.parametrize("radius_m, factor", [(1000.0, 200.0), (0.1, 5.0)])
def test_escape_is_found_by_every_integrator_at_any_scale(method, radius_m, factor):
    """A 0.1 m pebble with a 0.5 m escape sphere (r_esc^2 below 1 m^2): SI units, no
    threshold may assume sizes above 1. Radial escape at 3 v_esc from 2 radii."""
    ball = Ellipsoid("ball", radius_m, radius_m, radius_m, 2000.0, 1e6)
    r0 = 2.0 * radius_m
    v_esc = math.sqrt(2 * ball.mu_m3_s2 / r0)
    y0 = np.array([0.0, 0.0, r0, 0.0, 0.0, 3 * v_esc])  # along the spin axis
    r_esc = factor * radius_m
    duration = 10 * r_esc / v_esc
    s = PropagationSettings(method=method, escape_radius_factor=factor)
    tr = propagate("x", ball, gravity_model("point", ball), y0, duration, s)
    assert tr.status == "escape"
    assert 0.0 < tr.t_end_s < duration
    assert np.linalg.norm(tr.position(tr.t_end_s)) == pytest.approx(r_esc, rel=1e-9)
    assert tr.message == f"left r = {r_esc:.4g} m at t = {tr.t_end_s:.3f} s"


def test_the_osculating_period_needs_a_bound_orbit():
    """Exactly parabolic (energy 0.0 in floats, found by stepping v by ulps) and barely
    hyperbolic states are unbound: ValueError saying so, never a division by zero or a
    math domain error."""
    mu = GASPRA.mu_m3_s2
    parabolic = None
    for k in range(100):  # energy 0.5 v^2 - mu/z == 0.0 exactly, for some z and v
        z = 3 * GASPRA.a_m * (1 + 1e-3 * k)  # on the spin axis: rotating v = inertial v
        v0 = math.sqrt(2 * mu / z)
        for d in range(-8, 9):
            v = v0 + d * math.ulp(v0)
            if 0.5 * v * v - mu / z == 0.0:
                parabolic = (z, v)
                break
        if parabolic:
            break
    assert parabolic is not None
    msg = "osculating orbit is unbound .* an orbit period is undefined"
    z, v = parabolic
    for vz in (v, 1.0001 * v):
        with pytest.raises(ValueError, match=msg):
            osculating_period_s(np.array([0.0, 0.0, z, 0.0, 0.0, vz]), GASPRA)


def test_jacobi_integral_of_one_state_and_of_integer_states():
    """J = |v|^2/2 - w^2 (x^2 + y^2)/2 - mu/r by hand; one state (6,) gives a scalar; int32
    states (squares above 2^31) act as their float values."""
    g = gravity_model("point", GASPRA)
    w = GASPRA.omega_rad_s
    s = np.array([[60000, -45000, 52000, 70000, -3, 2], [-50000, 80000, 10000, 1, 60000, -4]])
    x, v = s[:, :3].astype(float), s[:, 3:].astype(float)
    want = (
        0.5 * np.sum(v * v, axis=1)
        - 0.5 * w**2 * (x[:, 0] ** 2 + x[:, 1] ** 2)
        - GASPRA.mu_m3_s2 / np.linalg.norm(x, axis=1)
    )
    np.testing.assert_allclose(jacobi_integral(s.astype(np.int32), g, w), want, rtol=1e-14)
    for row, j in zip(s, want, strict=True):
        assert np.ndim(jacobi_integral(row.astype(float), g, w)) == 0
        assert jacobi_integral(row.astype(float), g, w) == pytest.approx(j, rel=1e-14)


def test_stacked_dense_output_equals_scipys_ode_solution():
    """StackedDop853 evaluates scipy's own DOP853 polynomials: equal to OdeSolution to
    round-off at random times, at the step starts (x = 0) and ends, and a hair outside
    [t0, t_end] (Trajectory.state accepts 1e-9 s of slack); None for other solvers."""
    from scipy.integrate import solve_ivp

    def kepler(_t, y):  # a plane Kepler orbit, mu = 1, as two (x, y, 0) triples
        r3 = np.linalg.norm(y[:3]) ** 3
        return np.concatenate([y[3:], -y[:3] / r3])

    y0 = [1.0, 0.0, 0.0, 0.0, 1.2, 0.0]
    ref = solve_ivp(kepler, (0.0, 20.0), y0, method="DOP853", rtol=1e-10, dense_output=True)
    stacked = StackedDop853.build(ref.sol)
    assert isinstance(stacked, StackedDop853) and ref.t.size > 20
    t = np.concatenate(
        [np.random.default_rng(4).uniform(0.0, 20.0, 300), ref.t, [-1e-10, 20.0 + 1e-10]]
    )
    assert np.max(np.abs(stacked(t) - ref.sol(t).T)) < 1e-13
    rk45 = solve_ivp(kepler, (0.0, 1.0), y0, method="RK45", dense_output=True).sol
    assert StackedDop853.build(rk45) is None and StackedDop853.build(object()) is None


def test_state_outside_the_trajectory_is_refused_naming_it():
    tr = propagate(
        "relay-2", GASPRA, gravity_model("point", GASPRA), np.array([2e4, 0, 0, 0, 1.0, 0]), 1000.0
    )
    tr.state(np.array([0.0, 1000.0]))
    tr.state(np.array([-1e-10, 1000.0 + 1e-10]))  # round-off slack
    msg = r"time outside the trajectory \[0.0, 1000.0\] s of 'relay-2'"
    for bad in (-0.5, 1000.5, [10.0, -1e-6], [1000.0 + 1e-6, 10.0]):
        with pytest.raises(ValueError, match=msg):
            tr.state(bad)


@pytest.mark.parametrize(
    "t0, t1, step, want",
    [
        (0.0, 10.0, 3.0, [0.0, 2.5, 5.0, 7.5, 10.0]),  # ceil(10/3) = 4 intervals
        (5.0, 15.0, 2.5, [5.0, 7.5, 10.0, 12.5, 15.0]),  # an exact multiple
        (2.0, 3.0, 10.0, [2.0, 3.0]),  # a step longer than the trajectory: both ends
    ],
)
def test_sample_times_are_uniform_with_spacing_at_most_the_step(t0, t1, step, want):
    tr = Trajectory("x", 0.0, t0, t1, "ok", "", np.array([t0, t1]), np.zeros((2, 6)))
    np.testing.assert_allclose(tr.sample_times(step), want, rtol=0, atol=1e-12)


def test_inertial_to_body_of_one_state():
    rng = np.random.default_rng(8)
    w = GASPRA.omega_rad_s
    for s, t in zip(rng.normal(size=(5, 6)) * 1e4, rng.uniform(0, 1e5, 5), strict=True):
        r = _rz(-w * t) @ s[:3]  # by hand: rotate back, then remove w x r
        v = _rz(-w * t) @ s[3:] - np.cross([0.0, 0.0, w], r)
        np.testing.assert_allclose(
            inertial_to_body(s, t, w), np.concatenate([r, v]), rtol=0, atol=1e-9
        )


# --- orbit statistics ---------------------------------------------------------------------


def _kepler_ellipse(e=0.3, r_p=2000.0):
    """Equatorial prograde Kepler ellipse about BALL (a point mass), starting at periapsis
    on +x at t = 0: (rotating-frame state, a, period)."""
    mu = BALL.mu_m3_s2
    a = r_p / (1 - e)
    v_p = math.sqrt(mu * (1 + e) / r_p)
    y0 = inertial_to_body(np.array([r_p, 0.0, 0.0, 0.0, v_p, 0.0]), 0.0, BALL.omega_rad_s)
    return y0, a, 2 * math.pi * math.sqrt(a**3 / mu)


def test_orbit_statistics_of_a_kepler_ellipse_match_the_closed_forms():
    """Over one period of an equatorial ellipse (e = 0.3) about a point mass, with E the
    eccentric anomaly (t = (E - e sin E)/n, r = a (1 - e cos E)):
    time-mean radius a (1 + e^2/2); min/max radius a (1 -/+ e); altitude = radius - R;
    time-mean inertial speed sqrt(mu/a) (2/pi) E(e) (complete elliptic integral of the
    second kind, scipy.special.ellipe(e^2)); rotating-frame speed^2 = v^2 - 2 w h + w^2 r^2
    (h = sqrt(mu a (1 - e^2))), time-averaged by quadrature over E. Tolerance 1e-8 relative
    (the measured integration + interpolation error is ~1e-9)."""
    from scipy.integrate import quad
    from scipy.special import ellipe

    from relaysim.physics.orbit_stats import OrbitStats, orbit_statistics

    e = 0.3
    y0, a, period = _kepler_ellipse(e)
    g = _CountingPointMass(BALL)
    tr = propagate("relay", BALL, g, y0, period)
    st = orbit_statistics(tr, BALL, g, period)
    assert isinstance(st, OrbitStats)
    mu, w, big_r = BALL.mu_m3_s2, BALL.omega_rad_s, BALL.a_m
    h = math.sqrt(mu * a * (1 - e * e))

    def rot_speed_dt(ecc_anomaly):  # |v_rot| dt/dE * n
        r = a * (1 - e * math.cos(ecc_anomaly))
        v2 = mu * (2 / r - 1 / a)
        return math.sqrt(v2 - 2 * w * h + w * w * r * r) * (1 - e * math.cos(ecc_anomaly))

    rel = 1e-8
    assert (st.orbiter, st.status, st.message) == ("relay", "ok", "ran the full duration")
    assert st.end_s == tr.t_end_s == period and st.period_s == period
    assert st.n_orbits == pytest.approx(1.0, rel=1e-15)
    assert st.nfev == tr.nfev == g.calls
    assert st.n_samples == tr.sample_times(period / 2000.0).size  # default: period / 2000
    assert st.mean_radius_m == pytest.approx(a * (1 + e * e / 2), rel=rel)
    assert st.min_radius_m == pytest.approx(a * (1 - e), rel=rel)
    assert st.max_radius_m == pytest.approx(a * (1 + e), rel=rel)
    assert st.mean_altitude_m == pytest.approx(a * (1 + e * e / 2) - big_r, rel=rel)
    assert st.min_altitude_m == pytest.approx(a * (1 - e) - big_r, rel=rel)
    assert st.max_altitude_m == pytest.approx(a * (1 + e) - big_r, rel=rel)
    v_mean = math.sqrt(mu / a) * 2 / math.pi * ellipe(e * e)
    assert st.mean_speed_inertial_m_s == pytest.approx(v_mean, rel=rel)
    v_rot = quad(rot_speed_dt, 0.0, 2 * math.pi, epsrel=1e-13)[0] / (2 * math.pi)
    assert st.mean_speed_rotating_m_s == pytest.approx(v_rot, rel=rel)
    assert 0.0 < st.jacobi_rel_drift < 1e-9
    # an explicit step of period / 7 gives 8 samples; period 0 leaves n_orbits undefined
    coarse = orbit_statistics(tr, BALL, g, 0.0, step_s=period / 7)
    assert coarse.n_samples == 8 and math.isnan(coarse.n_orbits) and coarse.period_s == 0.0
    assert coarse.max_radius_m < st.max_radius_m  # 8 samples miss apoapsis (t = T/2)


def test_orbit_statistics_drift_is_over_the_integrator_nodes():
    """jacobi_rel_drift = max |J_k - J_0| / |J_0| over y_nodes, J by hand: three nodes at
    rest on the x axis at radii r_k (J = -w^2 r^2 / 2 - mu / r), between which the state
    is whatever the interpolant says (here constant)."""
    from relaysim.physics.orbit_stats import orbit_statistics

    g = gravity_model("point", BALL)
    w, mu = BALL.omega_rad_s, BALL.mu_m3_s2
    radii = np.array([3000.0, 3300.0, 2500.0])
    nodes = np.zeros((3, 6))
    nodes[:, 0] = radii
    j = -0.5 * w**2 * radii**2 - mu / radii
    want = np.max(np.abs(j - j[0])) / abs(j[0])
    assert want != pytest.approx(np.max(np.abs(j - j[1])) / abs(j[0]), rel=1e-3)
    tr = Trajectory(
        "x",
        w,
        0.0,
        2.0,
        "ok",
        "",
        np.array([0.0, 1.0, 2.0]),
        nodes,
        lambda t: np.tile(nodes[0], (len(t), 1)),
    )
    st = orbit_statistics(tr, BALL, g, 10.0, step_s=0.5)
    assert st.jacobi_rel_drift == pytest.approx(want, rel=1e-12)
    assert st.n_samples == 5 and st.n_orbits == pytest.approx(0.2)
    assert st.min_radius_m == st.max_radius_m == st.mean_radius_m == pytest.approx(3000.0)
    assert st.mean_speed_rotating_m_s == 0.0
    assert st.mean_speed_inertial_m_s == pytest.approx(w * 3000.0, rel=1e-12)


def test_orbit_statistics_of_short_and_one_instant_trajectories():
    """A run shorter than 1 s is still sampled (0.3 s at 0.1 s: 4 samples); a trajectory
    of one instant (started inside the body) is its one state, drift 0."""
    from relaysim.physics.orbit_stats import orbit_statistics

    g = gravity_model("point", BALL)
    y0 = np.array([0.0, 0.0, 1500.0, 0.0, 0.0, 0.2])  # on the spin axis, rising at 0.2 m/s
    tr = propagate("x", BALL, g, y0, 0.3)
    st = orbit_statistics(tr, BALL, g, 1e4, step_s=0.1)
    assert st.n_samples == 4
    assert st.min_radius_m == pytest.approx(1500.0, rel=1e-12)
    # z(t) = z0 + v t - g t^2 / 2, g = mu / z0^2 (the change of g over 6 cm: ~1e-12 m)
    z = (
        1500.0
        + 0.2 * np.arange(4) * 0.1
        - 0.5 * BALL.mu_m3_s2 / 1500.0**2 * (np.arange(4) * 0.1) ** 2
    )
    assert st.max_radius_m == pytest.approx(z[-1], abs=1e-9)
    assert st.mean_radius_m == pytest.approx((z[0] / 2 + z[1] + z[2] + z[3] / 2) / 3, abs=1e-9)
    inside = propagate("y", BALL, g, np.array([0.0, 0.0, 500.0, 0.0, 0.0, 0.0]), 10.0)
    st = orbit_statistics(inside, BALL, g, 1e4)
    assert (st.status, st.message, st.end_s) == (
        "impact",
        "initial state is inside or on the body",
        0.0,
    )
    assert st.n_samples == 1 and st.jacobi_rel_drift == 0.0 and st.nfev == 0
    assert st.min_radius_m == st.mean_radius_m == st.max_radius_m == 500.0
    assert st.min_altitude_m == st.mean_altitude_m == st.max_altitude_m == -500.0
