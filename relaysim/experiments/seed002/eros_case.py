"""Seed 002's Eros, its Sun and its orbits: the truth and the filters' models, stated once.

The truth (issue 15): Eros' gravity to degree 16 derived from the 7,790-facet NEAR mesh
(:func:`~relaysim.physics.fields.real_field`, constant density), with seed 002's
mu = 440,135 m^3/s^2 and omega = 3.3244e-4 rad/s (:func:`.filter_trade.eros_body`),
plus, where an experiment has them, the Sun's tidal pull at seed 002's fixed distance
of 218.155e6 km and cannonball radiation pressure (2 m^2, Cr 1, 1000 kg) with the
correct pressure (design.md: seed 002's 2.073e-7 N/m^2 is ten times low).

Choices seed 002 leaves open, made here (and stated in the README section):

- the Sun lies along the inertial +x axis, in the equatorial plane, fixed; no shadow;
- the orbits start on the +x axis, circular at the central-field speed sqrt(mu / r),
  equatorial (velocity along +y) or polar (velocity along +z) in the inertial frame;
- the mesh field's degree-1 terms (its origin is the mesh's, 47 m from the constant-
  density centre of mass) are part of the truth and known to every filter;
- position measurements at 1 Hz are replaced by normal points: one every ``dt_s``
  seconds with sigma / sqrt(dt_s / 1 s) per axis (the same information while dt_s is
  much shorter than the orbit; :mod:`.rate_check` measures the difference).

The truth sweep's second truth (:func:`mesh_truth_field`): the same derivation from the
1,708-facet Eros mesh, with the same mu and at the 7,790-facet mesh's reference radius,
so that the two truths' coefficients compare one to one.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ...physics.fields import FieldSource, inspect_source, real_field
from ...physics.forces import BodyFixedForce, GravityForce
from ...physics.harmonics import SphericalHarmonics, brillouin_radius_m
from ...physics.parameters import coefficient_term
from ...physics.polyhedron import Polyhedron, polyhedron_coefficients, read_mesh
from ...physics.real_bodies import bundled_file
from ...physics.sun import (
    AU_M,
    MU_SUN_M3_S2,
    P1_N_M2,
    SolarRadiationPressure,
    SunEphemeris,
    SunThirdBody,
    sphere_of_influence_m,
)
from .filter_trade import MU_M3_S2, OMEGA_RAD_S, eros_body

TRUTH_DEGREE = 16
"""Degree of the truth field (issue 15)."""
TRUTH_MESH = "eros007790.tab"
"""The bundled mesh the truth is derived from (7,790 facets)."""
SUN_DISTANCE_M = 218.155e9
"""Seed 002's Sun-Eros distance [m]."""
PAPER_SOI_M = 366.437e3
"""Seed 002's sphere of influence [m]."""
PAPER_P_SRP_N_M2 = 2.073e-7
"""Seed 002's radiation pressure at Eros [N/m^2] (a factor ten low)."""
PAPER_FLUX_W_M2 = 622.0
"""Seed 002's solar flux at Eros [W/m^2]."""
SRP_AREA_M2, SRP_CR, SRP_MASS_KG = 2.0, 1.0, 1000.0
"""Seed 002's cannonball spacecraft."""
SIGMA_1HZ_M = 10.0
"""Seed 002's position noise per axis at 1 Hz [m]."""


@functools.lru_cache(maxsize=1)
def truth_field() -> SphericalHarmonics:
    """Eros' degree-16 field from the 7,790-facet mesh, mu = 440,135 m^3/s^2 (cached).

    Returns
    -------
    SphericalHarmonics
        Body frame; reference radius = the mesh's Brillouin radius (17.68 km).
    """
    src = FieldSource("harmonics", shape_file=bundled_file(TRUTH_MESH), degree=TRUTH_DEGREE)
    return real_field(inspect_source(src), eros_body())


@functools.lru_cache(maxsize=2)
def mesh_truth_field(mesh: str, radius_m: float) -> SphericalHarmonics:
    """Eros' degree-16 field from a bundled mesh at a given reference radius (cached).

    The derivation of :func:`truth_field` (constant density, coefficients about the
    mesh's origin, seed 002's mu) for any bundled mesh; the reference radius is given so
    that fields of different meshes share it.

    Parameters
    ----------
    mesh : str
        A mesh file in ``relaysim/data/gravity`` (e.g. "EROS856Vert1708Fac.txt").
    radius_m : float
        Reference radius [m] (e.g. ``truth_field().radius_m``).

    Returns
    -------
    SphericalHarmonics
        Body frame, degree TRUTH_DEGREE.
    """
    v, f = read_mesh(bundled_file(mesh))
    c, s = polyhedron_coefficients(Polyhedron.from_gm(v, f, MU_M3_S2), TRUTH_DEGREE, radius_m)
    return field_from_arrays(c, s, radius_m, TRUTH_DEGREE)


def mesh_numbers(mesh: str) -> dict:
    """A bundled mesh's size: vertices, facets, volume and Brillouin radius.

    Parameters
    ----------
    mesh : str
        A mesh file in ``relaysim/data/gravity``.

    Returns
    -------
    dict
        mesh, vertices, facets, volume_km3, brillouin_km.
    """
    v, f = read_mesh(bundled_file(mesh))
    return {"mesh": mesh, "vertices": len(v), "facets": len(f),
            "volume_km3": Polyhedron.from_gm(v, f, MU_M3_S2).volume_m3 / 1e9,
            "brillouin_km": brillouin_radius_m(v) / 1e3}  # fmt: skip


def field_from_arrays(cbar: np.ndarray, sbar: np.ndarray, radius_m: float, degree: int):
    """A field of Eros from coefficient arrays (how a worker rebuilds the truth).

    Parameters
    ----------
    cbar, sbar : ndarray (L + 1, L + 1)
        Fully normalised coefficients.
    radius_m : float
        Reference radius [m].
    degree : int
        Degree used (<= L).

    Returns
    -------
    SphericalHarmonics
        With seed 002's mu.
    """
    return SphericalHarmonics(MU_M3_S2, radius_m, cbar, sbar, degree, body=eros_body())


def truncated(field: SphericalHarmonics, degree: int) -> SphericalHarmonics:
    """The field cut at ``degree`` (a filter's model: its coefficients at the truth's).

    Parameters
    ----------
    field : SphericalHarmonics
        The truth.
    degree : int
        Highest degree kept (0: a point mass).

    Returns
    -------
    SphericalHarmonics
        The same mu and radius.
    """
    return SphericalHarmonics(
        field.mu_m3_s2, field.radius_m, field.cbar, field.sbar, degree, body=field.body
    )


def coefficient_values(field: SphericalHarmonics, names) -> np.ndarray:
    """The field's values (P,) of coefficient parameter names ("C_n_m", "S_n_m").

    Parameters
    ----------
    field : SphericalHarmonics
        The field.
    names : sequence of str
        Coefficient names.

    Returns
    -------
    ndarray (P,)
        C̄nm / S̄nm [-].
    """
    out = []
    for name in names:
        kind, n, m = coefficient_term(name)
        out.append((field.cbar if kind == "C" else field.sbar)[n, m])
    return np.array(out, dtype=float)


def sun_ephemeris() -> SunEphemeris:
    """The Sun fixed at seed 002's distance along the inertial +x axis.

    Returns
    -------
    SunEphemeris
        Fixed position.
    """
    return SunEphemeris.fixed(SUN_DISTANCE_M, (1.0, 0.0, 0.0))


def sun_forces(extras, frame: str) -> list:
    """The Sun's forces named in ``extras`` ("sun", "srp") for a frame of integration.

    Parameters
    ----------
    extras : iterable of str
        Any of "sun" (tidal third body) and "srp" (radiation pressure).
    frame : str
        "inertial" or "rotating" (the body frame, spinning at omega).

    Returns
    -------
    list of ForceModel
        In the order asked.
    """
    w = 0.0 if frame == "inertial" else OMEGA_RAD_S
    out = []
    for name in extras:
        if name == "sun":
            out.append(SunThirdBody(sun_ephemeris(), omega_rad_s=w))
        elif name == "srp":
            out.append(SolarRadiationPressure(sun_ephemeris(), SRP_AREA_M2, SRP_MASS_KG,
                                              SRP_CR, omega_rad_s=w))  # fmt: skip
        else:
            raise ValueError(f"unknown perturbation {name!r}; valid: sun, srp")
    return out


def field_forces(field, frame: str) -> list:
    """The body's field as the force model of a frame of integration.

    Parameters
    ----------
    field : GravityModel
        Body-frame field.
    frame : str
        "inertial" (the field turned with the body) or "rotating".

    Returns
    -------
    list of ForceModel
        One force.
    """
    force = GravityForce(field)
    return [BodyFixedForce(force, OMEGA_RAD_S) if frame == "inertial" else force]


def circular_state(radius_m: float, plane: str, mu_m3_s2: float = MU_M3_S2) -> np.ndarray:
    """Rotating-frame state (6,) at t = 0 of a circular orbit of the central field.

    Parameters
    ----------
    radius_m : float
        Radius from the centre [m] (seed 002's "altitudes" are radii, design.md).
    plane : str
        "equatorial" (inertial velocity along +y) or "polar" (along +z).
    mu_m3_s2 : float, default MU_M3_S2
        GM [m^3/s^2].

    Returns
    -------
    ndarray (6,)
        [r, v] in the body frame [m, m/s] (the frames coincide at t = 0).
    """
    v = math.sqrt(mu_m3_s2 / radius_m)
    r = np.array([radius_m, 0.0, 0.0])
    v_in = {"equatorial": np.array([0.0, v, 0.0]), "polar": np.array([0.0, 0.0, v])}[plane]
    return np.concatenate([r, v_in - np.cross([0.0, 0.0, OMEGA_RAD_S], r)])


def normal_point_sigma_m(dt_s: float, sigma_1hz_m: float = SIGMA_1HZ_M) -> float:
    """Per-axis sigma [m] of one normal point standing for dt_s seconds of 1-Hz data.

    Parameters
    ----------
    dt_s : float
        Interval [s], >= 1.
    sigma_1hz_m : float, default SIGMA_1HZ_M
        Noise of one 1-Hz measurement [m].

    Returns
    -------
    float
        sigma / sqrt(dt_s / 1 s).
    """
    return sigma_1hz_m / math.sqrt(dt_s)


def sun_numbers() -> dict:
    """The Sun's numbers at Eros: sphere of influence, pressure, SRP acceleration.

    Returns
    -------
    dict
        soi_m (Laplace, ours), paper_soi_m, mu_for_paper_soi_m3_s2 (the GM that gives the
        paper's radius), p_srp_n_m2 (ours), paper_p_srp_n_m2, flux_over_c_n_m2 (seed
        002's 622 W/m^2 over c), a_srp_m_s2 (ours), paper_a_srp_m_s2.
    """
    soi = sphere_of_influence_m(SUN_DISTANCE_M, MU_M3_S2)
    p = P1_N_M2 * (AU_M / SUN_DISTANCE_M) ** 2
    return {
        "soi_m": soi,
        "paper_soi_m": PAPER_SOI_M,
        "mu_for_paper_soi_m3_s2": MU_SUN_M3_S2 * (PAPER_SOI_M / SUN_DISTANCE_M) ** 2.5,
        "p_srp_n_m2": p,
        "paper_p_srp_n_m2": PAPER_P_SRP_N_M2,
        "flux_over_c_n_m2": PAPER_FLUX_W_M2 / 299_792_458.0,
        "a_srp_m_s2": SRP_CR * SRP_AREA_M2 / SRP_MASS_KG * p,
        "paper_a_srp_m_s2": SRP_CR * SRP_AREA_M2 / SRP_MASS_KG * PAPER_P_SRP_N_M2,
    }


__all__ = [
    "MU_M3_S2",
    "OMEGA_RAD_S",
    "PAPER_SOI_M",
    "SIGMA_1HZ_M",
    "SUN_DISTANCE_M",
    "TRUTH_DEGREE",
    "TRUTH_MESH",
    "circular_state",
    "coefficient_values",
    "field_forces",
    "field_from_arrays",
    "mesh_numbers",
    "mesh_truth_field",
    "normal_point_sigma_m",
    "sun_ephemeris",
    "sun_forces",
    "sun_numbers",
    "truncated",
    "truth_field",
]
