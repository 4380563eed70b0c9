"""Benchmarks of the real gravity fields: batched spherical harmonics against a
per-point evaluation, polyhedron accelerations, an Eros orbit in a degree-16 field.

- :func:`harmonics_rates`: accelerations per second (with and without the gradient) of
  the batched field at degrees 8 and 16 on one core, beside the same field evaluated one
  point per call (the naive baseline) and, when installed, pyshtools' point routine.
- :func:`polyhedron_rates`: polyhedron accelerations per second at 1,708 and 7,790 facets.
- :func:`eros_orbit`: 10 orbits of Eros at 35 km in the degree-16 field derived from
  the 7,790-facet mesh (wall time, the field's derivation timed apart).
"""

from __future__ import annotations

import math
import time
from importlib.resources import files

import numpy as np

from ..physics.body import CATALOGUE
from ..physics.harmonics import SphericalHarmonics
from ..physics.polyhedron import Polyhedron, polyhedron_coefficients, read_mesh
from ..physics.propagate import PropagationSettings, propagate

EROS_GM_M3_S2 = 4.46275e5
"""Eros' GM in the NEAR-derived solutions [m^3/s^2] (the shared data's README)."""

_DATA = files("relaysim") / "data" / "gravity"


def _timed(fn, min_s: float = 0.3):
    """Seconds per call of fn (repeated until min_s has passed)."""
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= min_s:
            return dt / n


def harmonics_rates(degrees=(8, 16), n_points: int = 20_000, seed: int = 0) -> list[dict]:
    """Accelerations per second of the batched field against one point per call.

    Parameters
    ----------
    degrees : sequence of int, default (8, 16)
        Field degrees (random coefficients of a realistic size).
    n_points : int, default 20,000
        Points per batched call.
    seed : int, default 0
        Random seed.

    Returns
    -------
    list of dict
        Per degree: batched accelerations/s, with the gradient too, the one-point path's
        (numpy, the baseline), the compiled one-point kernel's, pyshtools' (NaN if not
        installed), and the largest difference between the batched and one-point paths.
    """
    rng = np.random.default_rng(seed)
    rows = []
    for degree in degrees:
        c = rng.normal(size=(degree + 1, degree + 1)) * 1e-3
        s = rng.normal(size=(degree + 1, degree + 1)) * 1e-3
        field = SphericalHarmonics(3e5, 1e4, c, s)
        u = rng.normal(size=(n_points, 3))
        pts = u / np.linalg.norm(u, axis=1)[:, None] * 2e4
        t_acc = _timed(lambda f=field, p=pts: f.acceleration(p))
        t_both = _timed(lambda f=field, p=pts: f.acceleration_and_gradient(p))
        few = pts[:200]
        t_point = _timed(lambda f=field, p=few: [f.acceleration(q[None]) for q in p]) / len(few)
        field.acceleration_xyz(*few[0])  # compile (or load) the kernel first
        t_kernel = _timed(lambda f=field, p=few: [f.acceleration_xyz(*q) for q in p]) / len(few)
        one = np.array([field.acceleration_xyz(*q) for q in few])
        diff = float(np.max(np.abs(one - field.acceleration(few))) / np.abs(one).max())
        rows.append(
            {
                "degree": degree,
                "batched_acc_per_s": n_points / t_acc,
                "batched_acc_and_gradient_per_s": n_points / t_both,
                "one_point_numpy_per_s": 1.0 / t_point,
                "one_point_kernel_per_s": 1.0 / t_kernel,
                "pyshtools_per_s": _pyshtools_rate(c, s, few),
                "batched_over_one_point": t_point * n_points / t_acc,
                "max_relative_difference": diff,
            }
        )
    return rows


def _pyshtools_rate(c, s, pts) -> float:
    """pyshtools' MakeGravGridPoint, points per second (NaN when not installed)."""
    try:
        import pyshtools
    except ImportError:
        return math.nan
    cilm = np.array([c, s])
    r = np.linalg.norm(pts, axis=1)
    lat = np.degrees(np.arcsin(pts[:, 2] / r))
    lon = np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))

    def run():
        for k in range(len(pts)):
            pyshtools.gravmag.MakeGravGridPoint(cilm, 3e5, 1e4, r[k], lat[k], lon[k])

    return len(pts) / _timed(run)


def polyhedron_rates(n_points: int = 256) -> list[dict]:
    """Polyhedron accelerations per second for the two Eros meshes.

    Parameters
    ----------
    n_points : int, default 256
        Points per call (35 km from the centre).

    Returns
    -------
    list of dict
        Per mesh: facets, edges, accelerations/s batched, one point per call with the
        numpy path (the naive baseline), and with the compiled one-point kernel the
        integrator calls.
    """
    rows = []
    u = np.random.default_rng(1).normal(size=(n_points, 3))
    pts = u / np.linalg.norm(u, axis=1)[:, None] * 35e3
    few = pts[:32]
    for name in ("EROS856Vert1708Fac.txt", "eros007790.tab"):
        v, f = read_mesh(_DATA / name)
        poly = Polyhedron.from_gm(v, f, EROS_GM_M3_S2)
        t = _timed(lambda p=poly: p.acceleration(pts), min_s=0.5)
        poly.acceleration_xyz(*pts[0])  # compile (or load) the kernel outside the timing
        t1 = _timed(lambda p=poly: [p.acceleration_xyz(*q) for q in few], min_s=0.5)
        t0 = _timed(lambda p=poly: [p.acceleration(q[None]) for q in few], min_s=0.5)
        rows.append({"mesh": name, "facets": len(f), "edges": len(poly._edge_ends),
                     "batched_acc_per_s": n_points / t,
                     "one_point_numpy_per_s": len(few) / t0,
                     "one_point_kernel_per_s": len(few) / t1})  # fmt: skip
    return rows


def eros_orbit(n_orbits: float = 10.0, radius_m: float = 35e3, degree: int = 16) -> dict:
    """An Eros orbit in the degree-16 field of the 7,790-facet mesh (rotating frame).

    Parameters
    ----------
    n_orbits : float, default 10
        Osculating periods of the circular start.
    radius_m : float, default 35 km
        The circular orbit's radius [m] (equatorial, prograde).
    degree : int, default 16
        Field degree.

    Returns
    -------
    dict
        coefficients_s (deriving the field from the mesh), propagation_s, nfev, status,
        the orbit's period [s].
    """
    body = CATALOGUE["eros"]
    v, f = read_mesh(_DATA / "eros007790.tab")
    poly = Polyhedron.from_gm(v, f, EROS_GM_M3_S2)
    t0 = time.perf_counter()
    c, s = polyhedron_coefficients(poly, degree, 16e3)
    t_coef = time.perf_counter() - t0
    field = SphericalHarmonics(EROS_GM_M3_S2, 16e3, c, s, body=body)
    field.acceleration_xyz(radius_m, 0.0, 0.0)  # the kernel compiled or loaded
    v_circ = math.sqrt(EROS_GM_M3_S2 / radius_m)
    state0 = np.array([radius_m, 0.0, 0.0, 0.0, v_circ - body.omega_rad_s * radius_m, 0.0])
    period = 2 * math.pi * math.sqrt(radius_m**3 / EROS_GM_M3_S2)
    t0 = time.perf_counter()
    tr = propagate("eros-16", body, field, state0, n_orbits * period, PropagationSettings())
    return {"orbits": n_orbits, "radius_km": radius_m / 1e3, "degree": degree,
            "coefficients_s": t_coef, "propagation_s": time.perf_counter() - t0,
            "nfev": tr.nfev, "status": tr.status, "period_s": period}  # fmt: skip


__all__ = ["EROS_GM_M3_S2", "eros_orbit", "harmonics_rates", "polyhedron_rates"]
