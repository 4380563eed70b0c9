"""Orbits in a spherical-harmonic field: the one-point kernel the integrator calls equals
the batched field, and the Jacobi integral (the field is conservative in the rotating
frame) is kept over 10 polar orbits in Vesta's real Dawn field."""

import math
from importlib.resources import files

import numpy as np
import pytest

from relaysim.physics import harmonics_kernel
from relaysim.physics.body import CATALOGUE
from relaysim.physics.harmonics import SphericalHarmonics
from relaysim.physics.harmonics_sources import read_harmonics_file
from relaysim.physics.propagate import PropagationSettings, jacobi_integral, propagate

VESTA = read_harmonics_file(files("relaysim") / "data" / "gravity" / "VESTA20H.txt")


@pytest.mark.parametrize("degree", [2, 8, 20])
def test_the_one_point_path_equals_the_batched_field(degree):
    field = SphericalHarmonics(VESTA.mu_m3_s2, VESTA.radius_m, VESTA.cbar, VESTA.sbar, degree)
    u = np.random.default_rng(degree).normal(size=(40, 3))
    pts = u / np.linalg.norm(u, axis=1)[:, None] * np.linspace(280e3, 2e6, 40)[:, None]
    pts = np.vstack([pts, [[0.0, 0.0, 3e5], [0.0, 0.0, -4e5]]])  # the poles too
    batched = field.acceleration(pts)
    one = np.array([field.acceleration_xyz(*p) for p in pts])
    np.testing.assert_allclose(one, batched, rtol=1e-13, atol=1e-15 * np.abs(batched).max())
    # the kernel's own Python (what numba compiles) gives the same
    plain = np.array(
        [harmonics_kernel.acceleration_one(*p, field.radius_m, field.mu_m3_s2, field._c, field._s)
         for p in pts[:5]]
    )  # fmt: skip
    np.testing.assert_allclose(plain, batched[:5], rtol=1e-13)


def test_jacobi_integral_is_kept_over_ten_polar_orbits_in_the_dawn_field():
    body = CATALOGUE["vesta"]
    field = SphericalHarmonics(VESTA.mu_m3_s2, VESTA.radius_m, VESTA.cbar, VESTA.sbar, body=body)
    r0, inc, w = 450e3, math.radians(80.0), body.omega_rad_s
    v_in = math.sqrt(VESTA.mu_m3_s2 / r0) * np.array([0.0, math.cos(inc), math.sin(inc)])
    pos = np.array([r0, 0.0, 0.0])
    state0 = np.concatenate([pos, v_in - np.cross([0.0, 0.0, w], pos)])
    period = 2 * math.pi * math.sqrt(r0**3 / VESTA.mu_m3_s2)
    tr = propagate("polar", body, field, state0, 10 * period, PropagationSettings())
    assert tr.status == "ok"
    jac = jacobi_integral(tr.y_nodes, field, w)  # at the integrator's own steps
    assert np.max(np.abs(jac - jac[0])) <= 1e-8 * abs(jac[0])  # measured 4.7e-11
