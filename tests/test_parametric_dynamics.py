"""Parametric dynamics for sequential estimation (physics/parameters.py, parametric.py,
variational.py and the Dynamics' ``*_with`` methods) against independent references:
central differences of fields rebuilt with a perturbed coefficient, fields (and Sun
forces) rebuilt with changed values, central differences of propagations, and single-state
integrations of rebuilt dynamics through the scalar right-hand side."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from relaysim.physics.body import CATALOGUE
from relaysim.physics.dynamics import Dynamics, propagate_stm
from relaysim.physics.forces import BodyFixedForce, GravityForce
from relaysim.physics.gravity import PointMass
from relaysim.physics.harmonics import SphericalHarmonics
from relaysim.physics.harmonics_sources import ellipsoid_coefficients
from relaysim.physics.parameters import coefficient_names, coefficient_term
from relaysim.physics.sun import AU_M, SolarRadiationPressure, SunEphemeris, SunThirdBody
from relaysim.physics.variational import propagate_points

GASPRA = CATALOGUE["gaspra"]
W = GASPRA.omega_rad_s
DEG = 6
FIXED_SUN = SunEphemeris.fixed(2.2e11, (0.3, -0.8, 0.2))
KEPLER_SUN = SunEphemeris(a_m=2.2 * AU_M, e=0.17, i_rad=0.07, m0_rad=1.0)
NAMES = ("mu", "C_2_0", "C_2_2", "S_2_2", "C_3_1", "S_4_3", "C_6_5", "C_1_0")
NAMES_ALL = (*NAMES, "sun_scale", "srp_scale")
AREA_M2, MASS_KG, CR = 40.0, 200.0, 1.4  # a large A/m: SRP ~1e-9 m/s^2 at 2.2 AU


def _coefficients(seed=3):
    c, s = ellipsoid_coefficients((GASPRA.a_m, GASPRA.b_m, GASPRA.c_m), DEG)
    rng = np.random.default_rng(seed)  # odd terms and S too, of a realistic size
    c, s = c + 1e-3 * rng.normal(size=c.shape), s + 1e-3 * rng.normal(size=s.shape)
    c[:2], s[:2] = 0.0, 0.0
    return c, s


C0, S0 = _coefficients()


def _field(mu=GASPRA.mu_m3_s2, changes=None):
    """The test field, rebuilt with mu and coefficients changed ({name: value})."""
    c, s = C0.copy(), S0.copy()
    for name, value in (changes or {}).items():
        kind, n, m = coefficient_term(name)
        (c if kind == "C" else s)[n, m] = value
    return SphericalHarmonics(mu, GASPRA.a_m, c, s)


def _rebuilt(values, names=NAMES, frame="rotating", sun=FIXED_SUN, t_sun=True):
    """Dynamics built from scratch with these values (sun_scale scales mu_sun)."""
    v = dict(zip(names, values, strict=True))
    changes = {k: x for k, x in v.items() if coefficient_term(k) is not None}
    field = GravityForce(_field(v.get("mu", GASPRA.mu_m3_s2), changes))
    w = W if frame == "rotating" else 0.0
    sun_k = dataclasses.replace(sun, mu_sun_m3_s2=sun.mu_sun_m3_s2 * v.get("sun_scale", 1.0))
    forces = [field if frame == "rotating" else BodyFixedForce(field, W)]
    if t_sun:
        forces += [
            SunThirdBody(sun_k, w),
            SolarRadiationPressure(sun, AREA_M2, MASS_KG, v.get("srp_scale", CR), None, w),
        ]
    return Dynamics(forces, w)


def _forces_only(dyn, t, r):
    """The sum of the force models (no frame terms), straight from each force."""
    return sum(f.acceleration(t, r) for f in dyn.forces)


def _points(n, seed=0, r_min=2.0e4, r_max=3.0e4):
    u = np.random.default_rng(seed).normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1)[:, None] * np.linspace(r_min, r_max, n)[:, None]


def _changed(nominal, k, seed=1):
    """K value vectors around the nominal ones: mu by up to 5 %, coefficients by 0.02."""
    rng = np.random.default_rng(seed)
    out = np.tile(nominal, (k, 1))
    for j, name in enumerate(NAMES_ALL[: len(nominal)]):
        if name == "mu":
            out[:, j] *= 1.0 + 0.05 * rng.uniform(-1, 1, k)
        elif name in ("sun_scale", "srp_scale"):
            out[:, j] *= 1.0 + 0.5 * rng.uniform(-1, 1, k)
        else:
            out[:, j] += 0.02 * rng.uniform(-1, 1, k)
    return out


def test_coefficient_names_and_the_fields_parameters():
    assert coefficient_names(2, 2) == ("C_2_0", "C_2_1", "S_2_1", "C_2_2", "S_2_2")
    assert len(coefficient_names(1, DEG)) == (DEG + 1) ** 2 - 1
    assert coefficient_names(3, 5)[0] == "C_3_0" and coefficient_names(3, 5)[-1] == "S_5_5"
    with pytest.raises(ValueError, match=r"^need 1 <= degree_min <= degree_max"):
        coefficient_names(0, 4)
    with pytest.raises(ValueError, match=r"^need 1 <= degree_min <= degree_max"):
        coefficient_names(4, 3)
    assert coefficient_term("S_12_3") == ("S", 12, 3) and coefficient_term("mu") is None
    assert coefficient_term("C_2") is None and coefficient_term("c_2_0") is None
    force = GravityForce(_field())
    assert force.parameters == ("mu", *coefficient_names(1, DEG))
    assert "C_0_0" not in force.parameter_set and "S_2_0" not in force.parameter_set
    assert GravityForce(PointMass(GASPRA)).parameters == ("mu",)
    msg = r"^force model 'harmonics' has no parameter C_7_0, S_2_0; valid: C_n_m/S_n_m to "
    with pytest.raises(ValueError, match=msg + r"degree 6, mu$"):
        force.partials(0.0, _points(1), ("S_2_0", "C_7_0", "mu"))
    dyn = Dynamics([force, SunThirdBody(FIXED_SUN)])
    with pytest.raises(ValueError, match=r"valid: C_n_m/S_n_m to degree 6, mu, sun_scale$"):
        dyn.parameter_partials(0.0, _points(1), ("C_9_9",))


@pytest.mark.parametrize("frame", ["rotating", "inertial"])
def test_coefficient_partials_equal_central_differences_of_rebuilt_fields(frame):
    # through Dynamics (and, inertial, through BodyFixedForce at a turned body)
    t = 7.3e3
    r = _points(12)
    dyn = _rebuilt([GASPRA.mu_m3_s2], ("mu",), frame, t_sun=False)
    got = dyn.parameter_partials(t, r, NAMES[1:])
    worst = 0.0
    for j, name in enumerate(NAMES[1:]):
        kind, n, m = coefficient_term(name)
        c0 = (C0 if kind == "C" else S0)[n, m]
        h = 1e-2
        plus = _rebuilt([c0 + h], (name,), frame, t_sun=False)
        minus = _rebuilt([c0 - h], (name,), frame, t_sun=False)
        fd = (_forces_only(plus, t, r) - _forces_only(minus, t, r)) / h / 2
        err = np.abs(got[:, :, j] - fd).max() / np.abs(fd).max()
        worst = max(worst, err)
    assert worst < 1e-7  # measured 1e-13 (the field is linear in its coefficients)
    # mu: d a / d mu = a / mu
    mu = GASPRA.mu_m3_s2
    plus = _rebuilt([mu * 1.001], ("mu",), frame, t_sun=False)
    minus = _rebuilt([mu * 0.999], ("mu",), frame, t_sun=False)
    fd = (_forces_only(plus, t, r) - _forces_only(minus, t, r)) / (0.002 * mu)
    np.testing.assert_allclose(dyn.parameter_partials(t, r, ("mu",))[:, :, 0], fd, rtol=1e-9)


@pytest.mark.parametrize("frame", ["rotating", "inertial"])
def test_values_equal_rebuilt_dynamics(frame):
    # K points, each with its own mu, coefficients, sun_scale and srp_scale: the
    # acceleration, y', the Jacobian and the partials equal dynamics built from scratch
    t, k = 4.1e3, 6
    dyn = _rebuilt(np.zeros(0), (), frame)
    nominal = dyn.parameter_values(NAMES_ALL)
    assert nominal[0] == GASPRA.mu_m3_s2 and list(nominal[-2:]) == [1.0, CR]
    assert nominal[2] == C0[2, 2] and nominal[3] == S0[2, 2]
    values = _changed(nominal, k)
    r = _points(k, seed=5)
    y = np.hstack([r, np.random.default_rng(2).normal(size=(k, 3))])
    acc = dyn.acceleration_with(t, r, NAMES_ALL, values)
    der, jac, par = dyn.variational_with(t, y, NAMES_ALL, values)
    # derivative_with takes the compiled kernel with each point's own coefficients (with
    # numba), variational_with the linear sum over the coefficient partials: two paths
    np.testing.assert_allclose(dyn.derivative_with(t, y, NAMES_ALL, values), der, rtol=1e-14)
    worst = {"a": 0.0, "y'": 0.0, "A": 0.0, "dp": 0.0}
    for i in range(k):
        ref = _rebuilt(values[i], NAMES_ALL, frame)
        a_ref = _forces_only(ref, t, r[i : i + 1])
        worst["a"] = max(worst["a"], np.abs(acc[i] - a_ref).max() / np.abs(a_ref).max())
        d_ref = ref.derivative(t, y[i])[0]
        worst["y'"] = max(worst["y'"], np.abs(der[i] - d_ref).max() / np.abs(d_ref[3:]).max())
        j_ref = ref.jacobian(t, y[i])[0]
        worst["A"] = max(
            worst["A"], np.abs(jac[i] - j_ref)[3:, :3].max() / np.abs(j_ref[3:, :3]).max()
        )
        np.testing.assert_array_equal(jac[i][:, 3:], j_ref[:, 3:])
        p_ref = ref.parameter_partials(t, r[i], NAMES_ALL)[0]
        p_ref[:, -2] /= values[i, -2]  # ref's sun_scale is relative to its scaled mu_sun
        rel = np.abs(par[i] - p_ref).max(axis=0) / np.abs(p_ref).max(axis=0)
        worst["dp"] = max(worst["dp"], rel.max())
    assert max(worst.values()) < 1e-12, worst  # measured 1e-15
    # at the nominal values the *_with path is the plain one
    np.testing.assert_allclose(dyn.derivative_with(t, y, NAMES_ALL, nominal),
                               dyn.derivative(t, y), rtol=1e-14, atol=0)  # fmt: skip


def test_sun_and_srp_scales_equal_rebuilt_forces():
    # the Sun's forces alone (their size is then what the tolerance is relative to),
    # in the rotating frame, with the body's shadow
    t, k = 2.5e3, 5
    names = ("sun_scale", "srp_scale")

    def sun_forces(scale=1.0, cr=CR):
        sun = dataclasses.replace(FIXED_SUN, mu_sun_m3_s2=FIXED_SUN.mu_sun_m3_s2 * scale)
        srp = SolarRadiationPressure(FIXED_SUN, AREA_M2, MASS_KG, cr, 8e3, W)
        return Dynamics([SunThirdBody(sun, W), srp], W)

    dyn = sun_forces()
    values = np.column_stack([np.linspace(0.5, 2.0, k), np.linspace(3.0, 0.0, k)])
    r = _points(k, seed=9)
    s = FIXED_SUN.in_rotating_frame(t, W)
    r[0] = -2e4 * s / np.linalg.norm(s)  # in the shadow
    y = np.hstack([r, np.ones((k, 3))])
    acc = dyn.acceleration_with(t, r, names, values)
    _, jac, par = dyn.variational_with(t, y, names, values)
    for i in range(k):
        ref = sun_forces(*values[i])
        a_ref = _forces_only(ref, t, r[i : i + 1])[0]
        np.testing.assert_allclose(acc[i], a_ref, rtol=1e-12, atol=1e-12 * np.abs(a_ref).max())
        j_ref = ref.jacobian(t, y[i])[0][3:, :3]
        np.testing.assert_allclose(jac[i][3:, :3], j_ref, rtol=0, atol=1e-12 * np.abs(j_ref).max())
        p_ref = ref.parameter_partials(t, r[i], names)[0] / np.array([values[i, 0], 1.0])
        np.testing.assert_allclose(par[i], p_ref, rtol=1e-12, atol=1e-30)
    assert np.all(par[0][:, 1] == 0.0) and np.all(par[3][:, 1] != 0.0)  # no SRP in the shadow


def _circular(n, seed, r_min=2.4e4, r_max=2.7e4, frame="rotating"):
    """States near circular orbits of radii r_min ... r_max (frame's velocity)."""
    r = _points(n, seed, r_min, r_max)
    rng = np.random.default_rng(seed + 1)
    t_hat = np.cross(r, rng.normal(size=(n, 3)))
    t_hat /= np.linalg.norm(t_hat, axis=1)[:, None]
    v = np.sqrt(GASPRA.mu_m3_s2 / np.linalg.norm(r, axis=1))[:, None] * t_hat
    if frame == "rotating":
        v -= np.cross([0.0, 0.0, W], r)
    return np.hstack([r, v])


def test_propagate_points_equals_single_state_integrations():
    # 6 states with their own values of every parameter, one stacked ODE over about an
    # orbit (45,000 s at 25 km), against each state integrated alone through the scalar
    # right-hand side of dynamics rebuilt with its values (an independent code path)
    t0, t1, k = 3.0e3, 4.8e4, 6
    dyn = _rebuilt(np.zeros(0), ())
    values = _changed(dyn.parameter_values(NAMES_ALL), k, seed=4)
    y0 = _circular(k, seed=2)
    got = propagate_points(dyn, t0, t1, y0, NAMES_ALL, values, rtol=1e-13)
    nominal = propagate_points(dyn, t0, t1, y0, rtol=1e-13)
    errors, nominal_errors = [], []
    for i in range(k):
        for rebuilt, out, errs in ((_rebuilt(values[i], NAMES_ALL), got, errors),
                                   (dyn, nominal, nominal_errors)):  # fmt: skip
            scale = np.repeat([np.linalg.norm(y0[i, :3]), np.linalg.norm(y0[i, 3:])], 3)
            ref = solve_ivp(rebuilt.rhs, (t0, t1), y0[i], method="DOP853", rtol=2.5e-14,
                            atol=2.5e-14 * scale).y[:, -1]  # fmt: skip
            errs.append(np.linalg.norm(out[i, :3] - ref[:3]))
    # measured 4e-8 m (7e-7 m at rtol 1e-12, where one state alone is off by 1.5e-6 m)
    assert max(errors) < 1e-6 and max(nominal_errors) < 1e-6
    # the values matter: the states moved apart by metres
    assert np.min(np.linalg.norm(got[:, :3] - nominal[:, :3], axis=1)) > 1.0
    np.testing.assert_array_equal(propagate_points(dyn, t0, t0, y0), y0)


STM_NAMES = ("mu", "C_2_2", "S_3_1", "sun_scale", "srp_scale")


def _kepler_dynamics(frame):
    """Nominal dynamics with the Sun on its Keplerian orbit (the forces depend on t)."""
    return _rebuilt(np.zeros(0), (), frame, sun=KEPLER_SUN)


@pytest.mark.parametrize("frame", ["rotating", "inertial"])
def test_propagate_stm_from_t0_at_values_equals_central_differences(frame):
    # Phi and the sensitivities from t0 > 0 at changed values against central differences
    # of propagations (all 22 perturbed states as one stacked ODE, so they share steps)
    dyn = _kepler_dynamics(frame)
    values = dyn.parameter_values(STM_NAMES) * [1.02, 1.0, 1.0, 1.3, 0.8]
    values[1:3] += [0.01, -0.005]
    y0 = _circular(1, seed=7, frame=frame)[0]
    t0, t = 6.0e3, 6.0e3 + np.array([2.0e3, 6.0e3, 1.2e4])
    sol = propagate_stm(dyn, y0, t, STM_NAMES, t0_s=t0, values=values)
    h_y = np.repeat([1.0, 3e-4], 3)  # [m], [m/s]
    h_p = np.array([1e-4 * values[0], 2e-4, 2e-4, 0.5, 0.5])
    ys = np.vstack([y0 + np.diag(h_y), y0 - np.diag(h_y), np.tile(y0, (10, 1))])
    vs = np.vstack([np.tile(values, (12, 1)), values + np.diag(h_p), values - np.diag(h_p)])
    errs_phi, errs_s, t_prev = [], [], t0
    for i, t_k in enumerate(t):
        ys = propagate_points(dyn, t_prev, t_k, ys, STM_NAMES, vs)
        t_prev = t_k
        fd_phi = ((ys[:6] - ys[6:12]) / (2 * h_y[:, None])).T
        fd_s = ((ys[12:17] - ys[17:]) / (2 * h_p[:, None])).T
        errs_phi.append(np.abs(sol.phi[i] - fd_phi).max() / np.abs(fd_phi).max())
        errs_s.append(np.abs(sol.sensitivity[i] - fd_s).max(0) / np.abs(fd_s).max(0))
    assert max(errs_phi) < 1e-6 and np.max(errs_s) < 1e-6  # measured 1e-8, 2e-8
    # t0 is honoured: the state is the one integrated from t0 (a stacked ODE of one)
    np.testing.assert_allclose(sol.y[-1], propagate_points(dyn, t0, t[-1], y0, STM_NAMES,
                               values)[0], rtol=0, atol=1e-6 * np.linalg.norm(y0[:3]))  # fmt: skip
    # and it matters: the Sun is elsewhere at t0 than at 0 (metres over 12,000 s)
    shifted = propagate_stm(dyn, y0, t - t0, STM_NAMES, values=values).y[-1]
    assert np.linalg.norm(shifted[:3] - sol.y[-1, :3]) > 1e-2


def test_coefficient_gradients_equal_central_differences():
    field = _field()
    r = _points(5, seed=11)
    terms = [("C", 2, 2), ("S", 3, 1), ("C", 6, 0), ("C", 1, 1)]
    got = field.coefficient_gradients(r, terms)
    h = 1.0
    for t in terms:
        fd = np.stack(
            [(field.coefficient_partials(r + h * e, [t])[t]
              - field.coefficient_partials(r - h * e, [t])[t]) / (2 * h) for e in np.eye(3)],
            axis=2,
        )  # fmt: skip
        np.testing.assert_allclose(got[t], fd, rtol=0, atol=1e-7 * np.abs(fd).max())
    assert field.coefficient_gradients(r, []) == {}


def test_all_coefficients_of_a_degree_20_field_at_once():
    # membership by set, one call per force model: 440 names at once, equal to the field's
    # own partials term by term
    rng = np.random.default_rng(8)
    field = SphericalHarmonics(GASPRA.mu_m3_s2, GASPRA.a_m, *(1e-3 * rng.normal(size=(2, 21, 21))))
    dyn = Dynamics([GravityForce(field), SunThirdBody(FIXED_SUN)])
    names = coefficient_names(1, 20)
    r = _points(3, seed=1, r_min=3e4, r_max=4e4)
    got = dyn.parameter_partials(0.0, r, names)
    ref = field.coefficient_partials(r, [coefficient_term(n) for n in names])
    for j, n in enumerate(names):
        np.testing.assert_array_equal(got[:, :, j], ref[coefficient_term(n)])
    np.testing.assert_allclose(dyn.parameter_values(names)[-1], field.sbar[20, 20], rtol=0)


def test_the_tidal_pull_keeps_its_digits():
    # Battin's form against 50-digit arithmetic (the direct difference kept ~9 digits)
    from decimal import Decimal, getcontext

    getcontext().prec = 50
    sun = SunThirdBody(FIXED_SUN)
    r = np.array([2.1e4, -1.3e4, 7e3])
    s = [Decimal(x) for x in FIXED_SUN.fixed_m]
    d = [Decimal(float(x)) - y for x, y in zip(r, s, strict=True)]
    dn, sn = sum(x * x for x in d).sqrt(), sum(x * x for x in s).sqrt()
    mu = Decimal(FIXED_SUN.mu_sun_m3_s2)
    ref = np.array([float(-mu * (x / dn**3 + y / sn**3)) for x, y in zip(d, s, strict=True)])
    tol = 1e-15 * np.abs(ref).max()  # measured 5e-16 (the direct form: 1.5e-9)
    np.testing.assert_allclose(sun.acceleration(0.0, r[None])[0], ref, rtol=0, atol=tol)
    np.testing.assert_allclose(sun.acceleration_xyz(0.0, *r), ref, rtol=0, atol=tol)


class _Drift:
    """A force model whose parameter has no known values."""

    name, parameters, time_dependent = "drift", ("k",), True

    def acceleration(self, t_s, r_m):
        return np.zeros((len(r_m), 3)) + 1e-9

    def gradient(self, t_s, r_m):
        return np.zeros((len(r_m), 3, 3))

    def partials(self, t_s, r_m, names):
        return {"k": np.ones((len(r_m), 3))}

    def acceleration_xyz(self, t_s, x, y, z):
        return 1e-9, 1e-9, 1e-9


def test_messages_and_shapes():
    dyn = Dynamics([GravityForce(_field()), _Drift()], W)
    r, y = _points(2), np.hstack([_points(2), np.ones((2, 3))])
    mu = GASPRA.mu_m3_s2
    # one vector of values for all points; other forces evaluated as they are
    one = dyn.derivative_with(0.0, y, ("mu",), [2 * mu])
    both = dyn.derivative_with(0.0, y, ("mu",), [[2 * mu], [2 * mu]])
    np.testing.assert_array_equal(one, both)
    # acceleration_with is the forces' sum, without the frame's terms
    np.testing.assert_allclose(dyn.acceleration_with(0.0, r, ("mu",), [mu]),
                               _forces_only(dyn, 0.0, r), rtol=1e-14)  # fmt: skip
    with pytest.raises(ValueError, match=r"^parameter names repeat: mu, mu$"):
        dyn.acceleration_with(0.0, r, ("mu", "mu"), [mu, mu])
    with pytest.raises(ValueError, match=r"^values must be \(2, 1\) or \(1,\), got \(3, 1\)$"):
        dyn.acceleration_with(0.0, r, ("mu",), np.ones((3, 1)))
    with pytest.raises(ValueError, match=r"^force model 'drift' cannot be evaluated at other"):
        dyn.acceleration_with(0.0, r, ("k",), [1.0])
    with pytest.raises(ValueError, match=r"^no force model has a parameter 'S_3_0'"):
        dyn.parameter_values(("S_3_0",))
    y0 = _circular(1, seed=3)[0]
    with pytest.raises(ValueError, match=r"^output times must be >= t0_s = 10.0 s"):
        propagate_stm(dyn, y0, [5.0, 20.0], t0_s=10.0)
    falling = Dynamics([GravityForce(PointMass(GASPRA))])
    with pytest.raises(RuntimeError, match=r"^integration of 2 states failed: "):
        propagate_points(falling, 0.0, 100.0, np.array([[1.0, 0, 0, 0, 0, 0]] * 2))
