"""A body's real gravity field, as a scenario asks for it: spherical harmonics (from a
coefficient file, derived from a shape mesh, or from the body's ellipsoid) or the
polyhedron of a mesh.

:class:`FieldSource` is what the scenario says (checked when it is loaded: the files are
read, the mesh is closed and outward, the degree is within the file's);
:func:`real_field` builds the field once per source and body (cached: deriving
degree-16 harmonics from a 7,790-facet mesh takes a few seconds) and gives a
:class:`~relaysim.physics.gravity.GravityModel`.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .body import Ellipsoid
from .gravity import GRAVITY_MODELS, GravityModel
from .harmonics import SphericalHarmonics, brillouin_radius_m
from .harmonics_sources import ellipsoid_coefficients, read_harmonics_file
from .polyhedron import Polyhedron, polyhedron_coefficients, read_mesh

MAX_DEGREE = 60
"""The largest harmonics degree a scenario uses (the key's bound; a file may hold more)."""

DERIVED_DEGREE = 8
"""The degree of harmonics derived from a mesh or the ellipsoid when none is given."""


@dataclass(frozen=True)
class FieldSource:
    """Where a harmonics or polyhedron field comes from.

    Parameters
    ----------
    model : str
        "harmonics" or "polyhedron".
    shape_file : str, optional
        A mesh file (absolute path).
    harmonics_file : str, optional
        A coefficient file (absolute path).
    degree : int, optional
        Harmonics degree (default: the file's, else DERIVED_DEGREE).
    file_gm_m3_s2 : float, optional
        The coefficient file's GM (None: the file gives none).
    file_degree : int, optional
        The coefficient file's largest degree.
    facets : int, default 0
        The mesh's facet count (for the cost estimate).
    brillouin_m : float, optional
        The mesh's Brillouin radius [m] (farthest vertex).
    """

    model: str
    shape_file: str | None = None
    harmonics_file: str | None = None
    degree: int | None = None
    file_gm_m3_s2: float | None = None
    file_degree: int | None = None
    facets: int = 0
    brillouin_m: float | None = None

    @property
    def field_degree(self) -> int:
        """The harmonics degree used."""
        if self.degree is not None:
            return self.degree
        return self.file_degree if self.file_degree is not None else DERIVED_DEGREE

    def describe(self) -> str:
        """One line for the summary: the model, its source and degree.

        Returns
        -------
        str
            E.g. "harmonics to degree 16 derived from eros007790.tab".
        """
        if self.model == "polyhedron":
            return f"polyhedron of {Path(self.shape_file).name} ({self.facets} facets)"
        if self.harmonics_file:
            src = f"from {Path(self.harmonics_file).name}"
        elif self.shape_file:
            src = f"derived from {Path(self.shape_file).name} ({self.facets} facets)"
        else:
            src = "of the homogeneous ellipsoid"
        return f"harmonics to degree {self.field_degree} {src}"


def inspect_source(source: FieldSource) -> FieldSource:
    """The source with what its files tell (GM, degree, facets, Brillouin radius).

    Parameters
    ----------
    source : FieldSource
        As the scenario gives it.

    Returns
    -------
    FieldSource
        With file_gm_m3_s2, file_degree, facets and brillouin_m filled in.

    Raises
    ------
    ValueError
        (HarmonicsFileError, MeshError) a file that cannot be read or is malformed, a
        mesh that is open or inside out, a degree above the file's.
    """
    out = source
    if source.harmonics_file:
        f = read_harmonics_file(source.harmonics_file)  # a CSV needs R and GM: refused
        if source.degree is not None and source.degree > f.degree:
            raise ValueError(
                f"{source.harmonics_file}: degree {source.degree} is above the file's {f.degree}"
            )
        if source.degree is None and f.degree > MAX_DEGREE:
            raise ValueError(
                f"{source.harmonics_file}: degree {f.degree} is above {MAX_DEGREE} (the "
                "unnormalised recursion overflows beyond ~150); set harmonics_degree"
            )
        gm = f.mu_m3_s2 if f.mu_m3_s2 == f.mu_m3_s2 else None
        out = dataclasses.replace(out, file_gm_m3_s2=gm, file_degree=f.degree)
    if source.shape_file:
        v, fac = read_mesh(source.shape_file)
        out = dataclasses.replace(out, facets=len(fac), brillouin_m=brillouin_radius_m(v))
    return out


@functools.lru_cache(maxsize=8)
def real_field(source: FieldSource, body: Ellipsoid) -> GravityModel:
    """The field of ``source`` for ``body`` (whose mu it takes), built once.

    Parameters
    ----------
    source : FieldSource
        An inspected source (:func:`inspect_source`).
    body : Ellipsoid
        The body: its mu [m^3/s^2] (for derived fields, the density follows) and, for
        harmonics of the ellipsoid, its semi-axes.

    Returns
    -------
    GravityModel
        A :class:`SphericalHarmonics` or a :class:`PolyhedronField`.
    """
    mu = body.mu_m3_s2
    if source.model == "polyhedron":
        v, f = read_mesh(source.shape_file)
        return PolyhedronField(Polyhedron.from_gm(v, f, mu), body)
    degree = source.field_degree
    if source.harmonics_file:
        fld = read_harmonics_file(source.harmonics_file)
        return SphericalHarmonics(mu, fld.radius_m, fld.cbar, fld.sbar, degree, body=body)
    if source.shape_file:
        v, f = read_mesh(source.shape_file)
        poly = Polyhedron.from_gm(v, f, mu)
        radius = brillouin_radius_m(v)
        c, s = polyhedron_coefficients(poly, degree, radius)
        return SphericalHarmonics(mu, radius, c, s, degree, body=body)
    c, s = ellipsoid_coefficients(body.semi_axes_m, degree)
    return SphericalHarmonics(mu, body.a_m, c, s, degree, body=body)


class PolyhedronField(GravityModel):
    """A :class:`~relaysim.physics.polyhedron.Polyhedron` as a gravity model.

    Parameters
    ----------
    polyhedron : Polyhedron
        The body's mesh and density.
    body : Ellipsoid
        The body it stands for.
    """

    name = "polyhedron"

    def __init__(self, polyhedron: Polyhedron, body: Ellipsoid):
        self.body = body
        self.polyhedron = polyhedron
        self.mu_m3_s2 = polyhedron.mu_m3_s2

    def _potential_impl(self, r: np.ndarray) -> np.ndarray:
        return self.polyhedron.potential(r)

    def _acceleration_impl(self, r: np.ndarray) -> np.ndarray:
        return self.polyhedron.acceleration(r)

    def _gradient_impl(self, r: np.ndarray) -> np.ndarray:
        return self.polyhedron.gradient(r)

    def acceleration_xyz(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """The acceleration at one point (the integrator's path, compiled with numba).

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame.

        Returns
        -------
        tuple of float
            (ax, ay, az) [m/s^2].
        """
        return self.polyhedron.acceleration_xyz(x, y, z)


REAL_FIELD_MODELS = {"harmonics": SphericalHarmonics, "polyhedron": PolyhedronField}
"""The gravity models built from files or derived (:func:`real_field`), beside
:data:`relaysim.physics.gravity.GRAVITY_MODELS`; the scenario's ``body.gravity`` takes
either."""

GRAVITY_CHOICES = {**GRAVITY_MODELS, **REAL_FIELD_MODELS}
"""Every value of ``body.gravity``: the ellipsoid models, then the real fields."""

COMPARE_GRAVITY = {"none": None, **GRAVITY_MODELS}
"""Values of ``output.compare_gravity``: the ellipsoid model a real-field run is rerun in
for the summary's what-if (its visibility and relay rates beside the real field's)."""

__all__ = [
    "COMPARE_GRAVITY",
    "DERIVED_DEGREE",
    "MAX_DEGREE",
    "GRAVITY_CHOICES",
    "REAL_FIELD_MODELS",
    "FieldSource",
    "PolyhedronField",
    "inspect_source",
    "real_field",
]
