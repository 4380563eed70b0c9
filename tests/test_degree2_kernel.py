"""The compiled degree-2 kernels against the numpy paths and scipy's DOP853 (issue 14).

The filters' legs in a c20c22 or point-mass field run on compiled right-hand sides and a
compiled DOP853 (relaysim.physics.degree2_kernel). They must be the same equations and
the same method: the references here are the Dynamics' numpy path (force models and
frame terms), its variational right-hand side, and scipy's solve_ivp(DOP853).
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from relaysim.physics import degree2_kernel as dk
from relaysim.physics.body import Ellipsoid
from relaysim.physics.dynamics import Dynamics, propagate_points, propagate_stm
from relaysim.physics.forces import BodyFixedForce, GravityForce
from relaysim.physics.gravity import C20C22, PointMass

pytest.importorskip("numba")

BODY = Ellipsoid("gaspra", 9500.0, 6000.0, 5500.0, 3500.0, 7 * 3600.0)  # seed 003's Gaspra
W = 2 * np.pi / (7 * 3600.0)
_RELAY = np.array([0.0, 1.25, 0.0, 2.95, 0.0, 1.65]) * np.repeat([9500.0, 9500.0 * W], 3)
STATES = _RELAY + np.array([[0.0] * 6, [100.0, -80.0, 50.0, 0.1, -0.05, 0.02],
                            [-300.0, 200.0, 100.0, -0.1, 0.1, 0.1]])  # fmt: skip
"""gaspra.toml's relay orbit (rotating frame) and two states near it."""


def _pair(field, omega=W):
    fast = Dynamics([GravityForce(field)], omega)
    slow = Dynamics([GravityForce(field)], omega)
    slow.degree2 = None  # the numpy path
    return fast, slow


@pytest.mark.parametrize("field", [C20C22(BODY), PointMass(BODY)], ids=["c20c22", "point"])
def test_derivative_and_variational_rhs_are_the_numpy_equations(field):
    fast, slow = _pair(field)
    assert fast.degree2 is not None and fast.flat_derivative() is not None
    a, b = fast.derivative(0.0, STATES), slow.derivative(0.0, STATES)
    # measured: equal to 1e-16 of the largest term
    assert np.max(np.abs(a - b) / np.abs(b).max(axis=1, keepdims=True)) < 1e-14
    rng = np.random.default_rng(1)
    phi = rng.standard_normal((6, 6))
    z = np.concatenate([STATES[0], phi.ravel()])
    got = fast.flat_stm_derivative()(z)
    want_a = slow.jacobian(0.0, STATES[0])[0] @ phi
    assert np.allclose(got[:6], b[0], rtol=1e-14, atol=0.0)
    assert np.max(np.abs(got[6:].reshape(6, 6) - want_a)) < 1e-14 * np.abs(want_a).max()
    # the pure-Python kernels (the code numba compiles) give the same numbers
    assert np.allclose(dk.derivative_points(STATES.ravel(), *fast.degree2), a.ravel(),
                       rtol=1e-15, atol=0.0)  # fmt: skip


def test_only_one_time_independent_degree2_field_takes_the_kernels():
    assert Dynamics([GravityForce(C20C22(BODY))], W).degree2 is not None
    assert (
        Dynamics([BodyFixedForce(GravityForce(C20C22(BODY)), W)], 0.0).degree2 is None
    )  # turns with t
    two = Dynamics([GravityForce(C20C22(BODY)), GravityForce(PointMass(BODY))], W)
    assert two.degree2 is None


@pytest.mark.parametrize("dt", [60.0, 7200.0])
def test_integrate_takes_scipys_dop853_steps(dt):
    fast, _ = _pair(C20C22(BODY))
    z0 = STATES.ravel()
    rtol = 1e-11
    atol = rtol * np.abs(z0) + 1e-9
    kernels = dk.compiled()
    z1, nfev, status = kernels[2](0, z0, 0.0, dt, rtol, atol, dt, *fast.degree2, *dk.tableau())
    ref = solve_ivp(lambda t, z: fast.flat_derivative()(z), (0.0, dt), z0, "DOP853",
                    rtol=rtol, atol=atol, first_step=dt)  # fmt: skip
    assert status == 0 and nfev == ref.nfev  # the same steps, accepted and rejected
    # measured: 1e-13 (60 s) and 1e-10 m (2 h) on positions of 1e4 m - rounding
    assert np.max(np.abs(z1 - ref.y[:, -1])) < 1e-9


def test_propagations_with_and_without_the_kernels_agree():
    fast, slow = _pair(C20C22(BODY))
    t = np.array([3600.0])
    a = propagate_stm(fast, STATES[0], t, (), 1e-11, first_step_s=3600.0)
    b = propagate_stm(slow, STATES[0], t, (), 1e-11, first_step_s=3600.0)
    assert a.nfev == b.nfev
    assert np.max(np.abs(a.y - b.y)) < 1e-8 and np.max(np.abs(a.phi - b.phi)) < 1e-8
    pa = propagate_points(fast, 0.0, 3600.0, STATES, first_step_s=3600.0)
    pb = propagate_points(slow, 0.0, 3600.0, STATES, first_step_s=3600.0)
    assert np.max(np.abs(pa - pb)) < 1e-8
    # backwards, or without a first step: scipy's own path, still the compiled rhs
    back = propagate_points(fast, 3600.0, 0.0, pa)
    assert np.max(np.abs(back - STATES)) < 1e-4
