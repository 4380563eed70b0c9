"""The compiled DOP853 of a lone degree-2 field takes scipy's steps, node for node.

``propagate`` runs :func:`relaysim.physics.degree2_kernel.trajectory` when the dynamics are
one time-independent point-mass or c20c22 field in the rotating frame. It is the algorithm
of ``scipy.integrate.ode``'s dop853 (scipy's C translation of Hairer's code) with the
same right-hand side term for term, so the nodes must equal those of the scipy path (run
here through a subclass of the field, which the compiled path does not take) bit for bit:
even seed 003's chaotic Tempel 2 orbit, where any difference in the last bit would grow
into another trajectory within its 886 days.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from scipy.integrate import ode

from relaysim.physics import degree2_kernel
from relaysim.physics.body import CATALOGUE
from relaysim.physics.dynamics import Dynamics
from relaysim.physics.forces import GravityForce
from relaysim.physics.gravity import C20C22, PointMass, gravity_model
from relaysim.physics.propagate import PropagationSettings, normalized_to_si, propagate

pytest.importorskip("numba")


class _ScipyC20C22(C20C22):
    """The same field; its own type keeps ``propagate`` on scipy's integrator."""


class _ScipyPointMass(PointMass):
    """The same point mass, on scipy's integrator."""


def _on_scipy(field):
    twin = copy.copy(field)
    twin.__class__ = {C20C22: _ScipyC20C22, PointMass: _ScipyPointMass}[type(field)]
    return twin


def _both(body, field, y0, duration_s, settings=None):
    w = body.omega_rad_s
    fast = Dynamics([GravityForce(field)], w)
    slow = Dynamics([GravityForce(_on_scipy(field))], w)
    assert fast.degree2 is not None and slow.degree2 is None  # the two paths
    settings = settings or PropagationSettings()
    a = propagate("o", body, fast, y0, duration_s, settings)
    b = propagate("o", body, slow, y0, duration_s, settings)
    return a, b


def _assert_same(a, b):
    assert (a.status, a.message, a.nfev) == (b.status, b.message, b.nfev)
    np.testing.assert_array_equal(a.t_nodes_s, b.t_nodes_s)
    np.testing.assert_array_equal(a.y_nodes, b.y_nodes)


@pytest.mark.parametrize(
    "body_name, state_n, n_orbits",
    [
        ("eros", [0.0, 1.5, 0.0, 1.95, 0.0, 0.65], 20),  # seed 003's Eros relay
        ("gaspra", [0.0, 1.25, 0.0, 2.95, 0.0, 1.65], 20),  # seed 003's Gaspra relay
    ],
)
def test_a_c20c22_orbit_has_scipys_nodes_bit_for_bit(body_name, state_n, n_orbits):
    body = CATALOGUE[body_name]
    y0 = normalized_to_si(np.array(state_n), body)
    a, b = _both(body, gravity_model("c20c22", body), y0, n_orbits * 2 * math.pi / body.omega_rad_s)
    assert a.status == "ok" and a.t_nodes_s.size > 500
    _assert_same(a, b)


@pytest.mark.slow
def test_the_chaotic_tempel2_orbit_has_scipys_nodes_over_its_886_days():
    """Seed 003's Tempel 2 scenario state, 100 osculating orbits (~70,000 steps)."""
    body = CATALOGUE["tempel2"]
    y0 = normalized_to_si(np.array([1.35, 0.0, 0.0, 0.0, -3.0, 0.35]), body)
    a, b = _both(body, gravity_model("c20c22", body), y0, 886.0 * 86400.0)
    assert a.status == "ok" and a.t_nodes_s.size > 50_000
    _assert_same(a, b)


def test_impact_and_escape_end_where_scipys_do():
    body = CATALOGUE["gaspra"]
    field = gravity_model("point", body)
    fall = np.array([0.0, 0.0, 2.0 * body.c_m, 0.0, 0.0, -5.0])
    a, b = _both(body, field, fall, 1e5)
    assert a.status == "impact"
    _assert_same(a, b)
    assert a.t_end_s == b.t_end_s and abs(body.shape_function(a.position(a.t_end_s))) < 1e-8
    v_esc = math.sqrt(2.0 * body.mu_m3_s2 / (2.0 * body.a_m))
    out = np.array([2.0 * body.a_m, 0.0, 0.0, 0.0, 0.0, 3.0 * v_esc])
    a, b = _both(body, field, out, 1e7, PropagationSettings(escape_radius_factor=20.0))
    assert a.status == "escape"
    _assert_same(a, b)


def test_a_fall_into_the_centre_fails_as_scipys_does():
    """No surface, no escape sphere, a point mass at rest at 1 km: the step shrinks to
    nothing at the singularity. Both stop with Hairer's IDID -3 at the same time."""
    mu, y0, t_end = 1e5, np.array([1e3, 0.0, 0.0, 0.0, 0.0, 0.0]), 1e4
    a, b, _, _, e5 = degree2_kernel.tableau()
    kernel = degree2_kernel.compiled_trajectory()
    t, y, nfev, status, event = kernel(
        y0, t_end, 1e-11, 1e-9, mu, 0.0, 0.0, 0.0, np.full(3, 1e30), math.inf, a, b, e5
    )
    assert (status, event) == (-3, 0)
    assert 0.0 < t[-1] < t_end and np.linalg.norm(y[-1, :3]) < 1.0

    calls = []

    def rhs(_t, s):  # PointMass.acceleration_xyz's formula, frame at rest
        calls.append(1)
        r2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2]
        k = -mu / (r2 * math.sqrt(r2))
        return [s[3], s[4], s[5], k * s[0], k * s[1], k * s[2]]

    nodes = []
    solver = ode(rhs).set_integrator("dop853", rtol=1e-11, atol=1e-9, nsteps=2**31 - 1)
    solver.set_solout(lambda tt, _s: nodes.append(tt))
    solver.set_initial_value(y0, 0.0)
    with pytest.warns(UserWarning, match="step size becomes too small"):
        solver.integrate(t_end)
    assert solver.get_return_code() == -3
    assert t[-1] == nodes[-1] and nfev == len(calls)
