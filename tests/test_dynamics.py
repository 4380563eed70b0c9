"""Force models as a sum, gravity gradients and the variational equations (physics/dynamics).

References: central finite differences of the acceleration and of the propagated state;
the Poisson equation (trace of the gravity gradient is -4 pi G rho inside a homogeneous
body, 0 outside); an inertial propagation of a rotation-invariant field.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE
from relaysim.physics.constants import G_M3_KG_S2 as G
from relaysim.physics.dynamics import Dynamics, propagate_stm
from relaysim.physics.forces import ForceModel, GravityForce
from relaysim.physics.gravity import GRAVITY_MODELS, PointMass, gravity_model
from relaysim.physics.propagate import osculating_period_s, propagate
from relaysim.physics.trajectory import body_to_inertial
from relaysim.scenario.load import load_scenario_path

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _fd_jacobian(f, r, h):
    """Central differences of f: (N, 3) -> (N, 3) at r, step h [m] -> (N, 3, 3)."""
    return np.stack([(f(r + h * e) - f(r - h * e)) / (2.0 * h) for e in np.eye(3)], axis=2)


@pytest.mark.parametrize("name", sorted(GRAVITY_MODELS))
def test_gravity_gradient_is_the_jacobian_of_the_acceleration(name):
    body = CATALOGUE["gaspra"]
    field = gravity_model(name, body)
    rng = np.random.default_rng(7)
    # points from deep inside to far outside the body (skip a thin shell at the surface,
    # where the exact field's gradient jumps)
    r = rng.normal(size=(300, 3)) * 1.5 * body.a_m
    f = body.shape_function(r)
    r = r[np.abs(f) > 0.05]
    g = field.gradient(r)
    fd = _fd_jacobian(field.acceleration, r, 1e-3)
    scale = np.abs(g).max(axis=(1, 2))
    assert np.max(np.abs(g - fd).max(axis=(1, 2)) / scale) < 1e-7
    np.testing.assert_allclose(g, np.swapaxes(g, 1, 2), rtol=0, atol=1e-15 * scale.max())
    assert g.shape == (len(r), 3, 3) and field.gradient(r[0]).shape == (3, 3)


def test_exact_field_obeys_poisson_inside_and_laplace_outside():
    body = CATALOGUE["vesta"]
    field = gravity_model("ellipsoid", body)
    rng = np.random.default_rng(3)
    r = rng.uniform(-1.0, 1.0, size=(2000, 3)) * 2.0 * body.semi_axes_m
    inside = body.shape_function(r) < 0.0
    tr = np.trace(field.gradient(r), axis1=1, axis2=2)
    four_pi_g_rho = 4.0 * math.pi * G * body.density_kg_m3  # [1/s^2]
    assert inside.sum() > 100 and (~inside).sum() > 100
    np.testing.assert_allclose(tr[inside], -four_pi_g_rho, rtol=1e-9)
    np.testing.assert_allclose(tr[~inside], 0.0, atol=1e-9 * four_pi_g_rho)


def test_point_mass_and_degree_two_fields_are_harmonic_outside():
    body = CATALOGUE["gaspra"]
    r = np.random.default_rng(5).normal(size=(50, 3)) * 3.0 * body.a_m
    r = r[np.linalg.norm(r, axis=1) > body.a_m]
    for name in ("point", "c20c22"):
        g = gravity_model(name, body).gradient(r)
        scale = np.abs(g).max()
        np.testing.assert_allclose(np.trace(g, axis1=1, axis2=2), 0.0, atol=1e-13 * scale)


def _scenario_orbit(file):
    sc = load_scenario_path(str(SCENARIOS / file))
    body = sc.body
    field = gravity_model(sc.gravity, body)
    y0 = sc.orbiters[0].state0_array
    return body, field, y0, osculating_period_s(y0, body)


@pytest.mark.parametrize("file", ["gaspra.toml", "vesta1.toml"])
def test_stm_matches_central_differences_over_one_orbit(file):
    body, field, y0, period = _scenario_orbit(file)
    dyn = Dynamics([GravityForce(field)], body.omega_rad_s)
    t = np.linspace(0.0, period, 5)
    sol = propagate_stm(dyn, y0, t)
    # central differences of the propagated state, one column per initial-state axis;
    # steps 1e-6 of the position and velocity scales (truncation ~ step^2, rounding
    # ~ rtol / step: both far below 1e-6)
    scale = np.array([np.linalg.norm(y0[:3])] * 3 + [np.linalg.norm(y0[3:])] * 3)
    h = 1e-5 * scale
    fd = np.empty((len(t), 6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h[j]
        plus = propagate_stm(dyn, y0 + e, t).y
        minus = propagate_stm(dyn, y0 - e, t).y
        fd[:, :, j] = (plus - minus) / (2.0 * h[j])
    # compare in units where every state component is O(1): Phi_ij * s_j / s_i
    d = scale[None, :, None]
    norm = lambda m: m * scale[None, None, :] / d  # noqa: E731
    rel = np.abs(norm(sol.phi) - norm(fd)).max(axis=(1, 2)) / np.abs(norm(fd)).max(axis=(1, 2))
    assert rel.max() <= 1e-6, rel
    np.testing.assert_allclose(sol.phi[0], np.eye(6), atol=1e-15)
    # the orbit itself is the propagator's (the same dynamics, another integrator)
    traj = propagate("o", body, field, y0, period)
    np.testing.assert_allclose(sol.y[-1, :3], traj.state(period)[:3],
                               rtol=0, atol=1e-6 * scale[0])  # fmt: skip
    # Liouville: the flow of a Hamiltonian system preserves volume, det Phi = 1
    np.testing.assert_allclose(np.linalg.det(sol.phi), 1.0, atol=1e-8)


def test_mu_sensitivity_matches_central_differences():
    body, field, y0, period = _scenario_orbit("gaspra.toml")
    t = np.linspace(0.0, period, 4)
    sol = propagate_stm(Dynamics([GravityForce(field)], body.omega_rad_s), y0, t, ("mu",))
    mu = field.mu_m3_s2
    dmu = 1e-6 * mu
    ys = []
    for m in (mu + dmu, mu - dmu):
        f = gravity_model("c20c22", body)
        f.mu_m3_s2 = m  # the same shape with another mass
        ys.append(propagate_stm(Dynamics([GravityForce(f)], body.omega_rad_s), y0, t).y)
    fd = (ys[0] - ys[1]) / (2.0 * dmu)
    s = sol.sensitivity[:, :, 0]
    assert sol.parameters == ("mu",) and sol.sensitivity.shape == (len(t), 6, 1)
    assert np.abs(s - fd).max() <= 1e-6 * np.abs(fd).max()
    assert np.all(s[0] == 0.0) and np.abs(fd[-1, :3]).max() * mu > 1.0  # moved by metres


def test_a_sum_of_forces_adds_accelerations_gradients_and_partials():
    body = CATALOGUE["ida"]
    pm, c2 = PointMass(body), gravity_model("c20c22", body)
    dyn = Dynamics([GravityForce(pm), GravityForce(c2)], 0.0)
    r = np.array([[3.0e4, -1.0e4, 5.0e3], [0.0, 4.0e4, -2.0e4]])
    y = np.hstack([r, np.ones_like(r)])
    np.testing.assert_allclose(dyn.acceleration(0.0, y), pm.acceleration(r) + c2.acceleration(r))
    jac = dyn.jacobian(0.0, y)
    np.testing.assert_allclose(jac[:, 3:, :3], pm.gradient(r) + c2.gradient(r))
    np.testing.assert_array_equal(jac[:, :3, 3:], np.broadcast_to(np.eye(3), (2, 3, 3)))
    np.testing.assert_array_equal(jac[:, :3, :3], 0.0)
    np.testing.assert_array_equal(jac[:, 3:, 3:], 0.0)  # inertial frame: no Coriolis
    with pytest.raises(ValueError, match="several force models have a parameter 'mu'"):
        dyn.parameter_partials(0.0, r, ("mu",))
    with pytest.raises(ValueError, match="no force model has a parameter 'cr'; valid: mu"):
        dyn.parameter_partials(0.0, r, ("cr",))
    for yk in y:  # the scalar path sums the forces too
        np.testing.assert_allclose(dyn.rhs(0.0, yk), dyn.derivative(0.0, yk)[0], rtol=1e-14)
    one = Dynamics([GravityForce(c2)])
    np.testing.assert_allclose(one.parameter_partials(0.0, r, ("mu",))[:, :, 0],
                               c2.acceleration(r) / c2.mu_m3_s2)  # fmt: skip
    with pytest.raises(ValueError, match="at least one force model"):
        Dynamics([])
    assert isinstance(GravityForce(pm), ForceModel)


def test_rotating_frame_jacobian_matches_differences_of_the_right_hand_side():
    body = CATALOGUE["gaspra"]
    dyn = Dynamics([GravityForce(gravity_model("ellipsoid", body))], body.omega_rad_s)
    y = np.array([1.2e4, -3.0e3, 4.0e3, 2.0, 5.0, -1.0])
    h = np.array([1e-2] * 3 + [1e-5] * 3)
    fd = np.stack(
        [(np.array(dyn.rhs(0.0, y + hj * e)) - np.array(dyn.rhs(0.0, y - hj * e))) / (2 * hj)
         for hj, e in zip(h, np.eye(6), strict=True)], axis=1,
    )  # fmt: skip
    jac = dyn.jacobian(0.0, y[None, :])[0]
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-12)
    w = body.omega_rad_s
    assert jac[3, 4] == pytest.approx(2.0 * w) and jac[4, 3] == pytest.approx(-2.0 * w)
    # the scalar path and the vectorised path agree
    np.testing.assert_allclose(dyn.rhs(0.0, y), dyn.derivative(0.0, y)[0], rtol=1e-14)


def test_rotating_and_inertial_dynamics_give_the_same_motion():
    # a point mass is rotation invariant: the rotating-frame dynamics (with its Coriolis and
    # centrifugal terms) and the inertial dynamics must describe the same motion
    body = CATALOGUE["gaspra"]
    w = body.omega_rad_s
    y0 = np.array([2.0e4, 0.0, 3.0e3, 0.0, 3.0, 1.0])
    t = np.linspace(0.0, 4.0e4, 9)
    rot = propagate_stm(Dynamics([GravityForce(PointMass(body))], w), y0, t)
    ine = propagate_stm(Dynamics([GravityForce(PointMass(body))], 0.0),
                        body_to_inertial(y0, 0.0, w), t)  # fmt: skip
    conv = np.array([body_to_inertial(rot.y[k], t[k], w) for k in range(len(t))])
    np.testing.assert_allclose(conv[:, :3], ine.y[:, :3], rtol=0, atol=1e-4)
    np.testing.assert_allclose(conv[:, 3:], ine.y[:, 3:], rtol=0, atol=1e-8)


def test_propagate_accepts_a_dynamics_and_checks_its_frame():
    body = CATALOGUE["gaspra"]
    field = gravity_model("c20c22", body)
    y0 = np.array([0.0, 1.25 * body.a_m, 0.0, 2.95 * body.a_m * body.omega_rad_s, 0.0,
                   1.65 * body.a_m * body.omega_rad_s])  # fmt: skip
    a = propagate("o", body, field, y0, 3.0e4)
    b = propagate("o", body, Dynamics([GravityForce(field)], body.omega_rad_s), y0, 3.0e4)
    t = np.linspace(0.0, 3.0e4, 7)
    np.testing.assert_array_equal(a.state(t), b.state(t))
    w2 = 2.0 * body.omega_rad_s  # neither the body's rate nor 0 (inertial, test_inertial)
    with pytest.raises(ValueError, match=f"spins at {w2} rad/s"):
        propagate("o", body, Dynamics([GravityForce(field)], w2), y0, 3.0e4)


class _LinearInTime:
    """A test force: a uniform acceleration (k t, 0, 0) [m/s^2], time-dependent."""

    name = "linear-in-time"
    parameters = ("k",)
    time_dependent = True

    def __init__(self, k):
        self.k = k

    def acceleration(self, t_s, r_m):
        r = np.atleast_2d(r_m)
        return np.column_stack([np.full(len(r), self.k * t_s), np.zeros(len(r)), np.zeros(len(r))])

    def gradient(self, t_s, r_m):
        return np.zeros((len(np.atleast_2d(r_m)), 3, 3))

    def partials(self, t_s, r_m, names):
        return {
            "k": np.column_stack(
                [np.full(len(np.atleast_2d(r_m)), t_s), np.zeros((len(np.atleast_2d(r_m)), 2))]
            )
        }

    def acceleration_xyz(self, t_s, x, y, z):
        return self.k * t_s, 0.0, 0.0


def test_several_forces_in_a_rotating_frame_sum_on_both_paths():
    # the scalar path of a sum of forces (the integrator's) against the vectorised path,
    # in a spinning frame, with a time-dependent force: Coriolis, centrifugal and t enter
    body = CATALOGUE["gaspra"]
    w = body.omega_rad_s
    fields = [GravityForce(PointMass(body)), GravityForce(gravity_model("c20c22", body))]
    dyn = Dynamics([*fields, _LinearInTime(1e-9)], w)
    rng = np.random.default_rng(11)
    for t in (0.0, 7.0e3):
        for y in np.hstack([rng.normal(size=(5, 3)) * 2e4, rng.normal(size=(5, 3))]):
            np.testing.assert_allclose(dyn.rhs(t, y), dyn.derivative(t, y)[0], rtol=1e-13)
    # the one-field fast path gives the same numbers as the sum of that field alone
    one = Dynamics(fields[1:], w)
    y = np.array([1.5e4, -4e3, 2e3, 1.0, 3.0, -0.5])
    np.testing.assert_allclose(one.rhs(0.0, y), one.derivative(0.0, y)[0], rtol=1e-14)
    assert dyn.rhs(7.0e3, np.zeros(6) + 1e4)[3] == pytest.approx(
        Dynamics(fields, w).rhs(7.0e3, np.zeros(6) + 1e4)[3] + 7.0e-6, rel=1e-12
    )


def test_a_time_dependent_force_through_both_integrators():
    # propagate() (Fortran DOP853, Hermite interpolation on exact accelerations at each
    # node's own time) and propagate_stm (solve_ivp) agree on a time-dependent force
    body = CATALOGUE["gaspra"]
    dyn = Dynamics([GravityForce(PointMass(body)), _LinearInTime(2e-10)], body.omega_rad_s)
    y0 = np.array([2.0e4, 0.0, 0.0, 0.0, 4.0, 0.5])
    t = np.linspace(0.0, 2.0e4, 6)
    a = propagate("o", body, dyn, y0, t[-1])
    b = propagate_stm(dyn, y0, t)
    np.testing.assert_allclose(a.state(t)[:, :3], b.y[:, :3], rtol=0, atol=1e-3)
    mid = t[:-1] + 1.7e3  # between nodes: the interpolant used each node's own time
    np.testing.assert_allclose(a.state(mid)[:, :3], propagate_stm(dyn, y0, mid).y[:, :3],
                               rtol=0, atol=1e-3)  # fmt: skip


def test_parameter_scale_of_mu_is_mu():
    # the tolerance scale of a parameter is |a| / |d a / d p|; for mu that is mu itself
    from relaysim.physics.dynamics import _parameter_scales

    body = CATALOGUE["gaspra"]
    dyn = Dynamics([GravityForce(gravity_model("c20c22", body))], body.omega_rad_s)
    y0 = np.array([2.0e4, 3.0e3, 1.0e3, 0.0, 4.0, 0.5])
    assert _parameter_scales(dyn, y0, ("mu",))[0] == pytest.approx(body.mu_m3_s2, rel=1e-12)
    assert _parameter_scales(dyn, y0, ()).shape == (0,)


def test_names_defaults_and_messages_of_the_force_interface():
    body = CATALOGUE["gaspra"]
    pm = GravityForce(PointMass(body))
    assert pm.name == "point" and pm.parameters == ("mu",) and not pm.time_dependent
    assert Dynamics([pm]).omega_rad_s == 0.0  # inertial by default
    r = np.array([[2.0e4, 1.0e3, -3.0e3]])
    with pytest.raises(ValueError, match=r"^Dynamics needs at least one force model$"):
        Dynamics([])
    msg = r"^force model 'point' has no parameter cr, x; valid: mu$"
    with pytest.raises(ValueError, match=msg):
        pm.partials(0.0, r, ("x", "cr", "mu"))
    two = Dynamics([pm, _LinearInTime(1e-9)])
    with pytest.raises(ValueError, match=r"^no force model has a parameter 'cr'; valid: k, mu$"):
        two.parameter_partials(0.0, r, ("cr",))
    # each parameter's partial comes from its own force model, at the given time
    got = two.parameter_partials(5.0, r, ("k", "mu"))
    np.testing.assert_allclose(got[0, :, 0], [5.0, 0.0, 0.0])
    np.testing.assert_allclose(got[0, :, 1], pm.acceleration(0.0, r)[0] / body.mu_m3_s2)


def test_stm_solution_fields():
    body = CATALOGUE["gaspra"]
    dyn = Dynamics([GravityForce(PointMass(body))], body.omega_rad_s)
    t = np.array([0.0, 1.0e3, 2.0e3])
    sol = propagate_stm(dyn, np.array([2.0e4, 0.0, 0.0, 0.0, 4.0, 0.5]), t, ("mu",))
    np.testing.assert_array_equal(sol.t_s, t)
    assert sol.y.shape == (3, 6) and sol.phi.shape == (3, 6, 6)
    assert sol.sensitivity.shape == (3, 6, 1) and sol.nfev > 0


def test_the_one_state_jacobian_equals_the_batched_one():
    # jacobian_one (the variational path: c20c22's plain-float gradient, else numpy)
    # equals jacobian() in the rotating and the inertial frame
    from relaysim.physics.body import CATALOGUE
    from relaysim.physics.forces import BodyFixedForce, GravityForce
    from relaysim.physics.gravity import gravity_model

    body = CATALOGUE["gaspra"]
    w = body.omega_rad_s
    y = np.array([2.0e4, 3.0e3, 5.0e3, 1.0, 2.0, -0.5])
    for name in ("c20c22", "ellipsoid"):
        field = gravity_model(name, body)
        for dyn in (Dynamics([GravityForce(field)], w),
                    Dynamics([BodyFixedForce(GravityForce(field), w)], 0.0)):  # fmt: skip
            ref = dyn.jacobian(123.0, y)[0]
            np.testing.assert_allclose(dyn.jacobian_one(123.0, y), ref, rtol=0,
                                       atol=1e-13 * np.abs(ref[3:, :3]).max())  # fmt: skip
