"""Catalogue bodies from real data: Eros from NEAR's shape, Vesta from Dawn's field.

:data:`REAL_BODIES` extends the seed papers' :data:`~relaysim.physics.body.CATALOGUE`
with bodies whose gravity comes from the data bundled in ``relaysim/data/gravity``
(provenance in its README). Each entry gives:

- the body's ellipsoid, used for the surface sites, visibility and the start-inside
  check of the ellipsoid models: for Eros the equal-volume ellipsoid with the mesh's
  second moments along the mesh axes (:func:`equal_volume_ellipsoid_m`; the mesh's
  principal axes are turned 9.3 degrees about +z from its x axis, the body frame stays
  the mesh's); for Vesta Dawn's best-fit ellipsoid;
- its GM and spin period (the density is the one that gives that GM in the ellipsoid);
- its default gravity model and the bundled file that feeds it.

Numbers and their sources:

- Eros: GM 4.46275e5 m^3/s^2 (the NEAR solution quoted by the shared data's README);
  spin period 5.27025547 h (NEAR, Miller et al. 2002, Icarus 155); semi-axes from
  ``eros007790.tab`` (16.810, 6.511, 5.509 km; ``tests/test_real_bodies.py`` rebuilds
  them from the mesh); default field: degree-16 harmonics derived from that mesh
  (seed 002's truth), ``gravity = "polyhedron"`` flies the mesh itself.
- Vesta: GM and field from ``VESTA20H.txt`` (Dawn, degree 20); ellipsoid 286.3, 278.6,
  223.2 km and spin period 5.342128 h (Russell et al. 2012, Science 336).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources

import numpy as np

from .body import CATALOGUE, Ellipsoid
from .constants import G_M3_KG_S2


def bundled_file(name: str) -> str:
    """The path of a data file bundled in ``relaysim/data/gravity``.

    Parameters
    ----------
    name : str
        The file's name (e.g. "eros007790.tab").

    Returns
    -------
    str
        Its absolute path.
    """
    return str(resources.files("relaysim") / "data" / "gravity" / name)


def equal_volume_ellipsoid_m(vertices_m: np.ndarray, facets: np.ndarray) -> np.ndarray:
    """Semi-axes (3,) [m] of the ellipsoid with a closed mesh's volume and second moments.

    The central second moments J_ii = integral (x_i - x̄_i)^2 dV along the mesh's own
    axes (exact, over the facet tetrahedra from the origin: integral x x^T dV = V/20
    (a a^T + b b^T + c c^T + s s^T), s = a + b + c) give an ellipsoid's a_i^2 = 5 J_ii / V;
    the axes are then scaled by one factor to the mesh's volume.

    Parameters
    ----------
    vertices_m : ndarray (V, 3)
        Vertices [m].
    facets : ndarray (F, 3)
        Outward-oriented triangles (0-based vertex indices).

    Returns
    -------
    ndarray (3,)
        Semi-axes along x, y, z [m] (not sorted).
    """
    a, b, c = (vertices_m[facets[:, k]] for k in range(3))
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    s = a + b + c
    outer = sum(np.einsum("ni,nj->nij", p, p) for p in (a, b, c, s))
    second = np.einsum("n,nij->ij", vol / 20.0, outer)
    total = vol.sum()
    centre = (vol[:, None] * s / 4.0).sum(axis=0) / total
    central = second - total * np.outer(centre, centre)
    axes = np.sqrt(5.0 * np.diag(central) / total)
    return axes * (total / (4.0 / 3.0 * math.pi * axes.prod())) ** (1.0 / 3.0)


@dataclass(frozen=True)
class RealBody:
    """A catalogue body with its real gravity data.

    Parameters
    ----------
    body : Ellipsoid
        Its ellipsoid (sites, visibility), spin and density (from the GM).
    gravity : str
        The default gravity model ("harmonics" or "polyhedron").
    shape_file, harmonics_file : str or None
        Bundled file names (:func:`bundled_file`).
    harmonics_degree : int or None
        The default degree (None: the file's).
    """

    body: Ellipsoid
    gravity: str
    shape_file: str | None = None
    harmonics_file: str | None = None
    harmonics_degree: int | None = None


def _real(name, axes_km, gm_m3_s2, spin_h, **field) -> RealBody:
    a, b, c = (x * 1e3 for x in axes_km)
    rho = gm_m3_s2 / (G_M3_KG_S2 * 4.0 / 3.0 * math.pi * a * b * c)
    return RealBody(Ellipsoid(name, a, b, c, rho, spin_h * 3600.0), **field)


REAL_BODIES: dict[str, RealBody] = {
    "eros-near": _real(
        "eros-near", (16.80996, 6.51147, 5.50932), 4.46275e5, 5.27025547,
        gravity="harmonics", shape_file="eros007790.tab", harmonics_degree=16,
    ),
    "vesta-dawn": _real(
        "vesta-dawn", (286.3, 278.6, 223.2), 1.72882e10, 5.342128,
        gravity="harmonics", harmonics_file="VESTA20H.txt",
    ),
}  # fmt: skip
"""Catalogue bodies from real data, keyed by the name a scenario uses in ``body.catalogue``."""

BODIES: dict[str, Ellipsoid] = {**CATALOGUE, **{k: v.body for k, v in REAL_BODIES.items()}}
"""Every ``body.catalogue`` name: the seed papers' bodies and the real ones."""

__all__ = ["BODIES", "REAL_BODIES", "RealBody", "bundled_file", "equal_volume_ellipsoid_m"]
