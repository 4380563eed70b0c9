"""Probe sites on the surface of an ellipsoidal body.

Sites are given by planetocentric latitude and longitude: the site is the point where
the ray from the centre along (cos lat cos lon, cos lat sin lon, sin lat) meets the
ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1. Its outward unit normal is the normalised
gradient (x/a^2, y/b^2, z/c^2) / |...|. Positions are body-frame, metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .body import Ellipsoid


@dataclass(frozen=True, eq=False)
class Site:
    """A surface site (compared and hashed by identity: it holds arrays).

    Parameters
    ----------
    name : str
        The site's (probe's) name.
    lat_rad : float
        Planetocentric latitude [rad].
    lon_rad : float
        Planetocentric longitude [rad].
    r_m : ndarray (3,)
        Position on the ellipsoid [m], body frame.
    normal : ndarray (3,)
        Outward unit normal [-], body frame.
    """

    name: str
    lat_rad: float
    lon_rad: float
    r_m: np.ndarray
    normal: np.ndarray


def _check_angle(value: float, arg: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{arg} must be a real number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{arg} must be finite, got {x}")
    return x


def site_from_latlon(body: Ellipsoid, name: str, lat_rad: float, lon_rad: float) -> Site:
    """The site at planetocentric (lat_rad, lon_rad) [rad] on ``body``.

    Raises ValueError naming the argument when lat_rad is outside [-pi/2, pi/2] or
    either angle is not finite.

    Parameters
    ----------
    body : Ellipsoid
        The body the site is on.
    name : str
        The site's name.
    lat_rad : float
        Planetocentric latitude [rad], in [-pi/2, pi/2].
    lon_rad : float
        Planetocentric longitude [rad], any finite value (kept as given).

    Returns
    -------
    Site
        The site, with read-only position (3,) [m] and outward unit normal (3,).

    Raises
    ------
    ValueError
        If an angle is not a finite real number, or lat_rad is outside [-pi/2, pi/2].
    """
    lat = _check_angle(lat_rad, "lat_rad")
    lon = _check_angle(lon_rad, "lon_rad")
    if abs(lat) > math.pi / 2.0:
        raise ValueError(f"lat_rad must lie in [-pi/2, pi/2], got {lat} rad")
    axes = body.semi_axes_m
    u = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    r = u / math.sqrt(float(np.sum((u / axes) ** 2)))
    g = r / axes**2
    n = g / np.linalg.norm(g)
    r.setflags(write=False)
    n.setflags(write=False)
    return Site(name, lat, lon, r, n)


def paper_layout(
    body: Ellipsoid,
    lats_rad: Sequence[float],
    rng: np.random.Generator,
    names: Sequence[str] | None = None,
) -> list[Site]:
    """Seed 003's six-probe placement ("longitudinal pairs with reversed orientation").

    Interpretation used here (seed 003 section 2 is informal): three latitudes
    lat_0, lat_1, lat_2 (``lats_rad``, shape (3,)). Three angles theta_k, k = 0, 1, 2,
    are drawn independently, uniform on [0, 2 pi), from ``rng`` (in that order, one
    ``rng.uniform(0, 2 pi, 3)`` call). Probe k and probe k+3 form a pair:

    - probe k   at (lat_k,             lon = theta_k),
    - probe k+3 at (lat_{(k+1) mod 3}, lon = theta_k + pi),

    so each pair is split across two latitudes, every latitude carries two probes, and
    the two probes of a pair are on opposite sides of the spin axis. Longitudes are
    wrapped to (-pi, pi]. Default names are "p1" ... "p6" (probe k is "p{k+1}"), i.e.
    p1-p3 carry the drawn angles and p4-p6 their antipodal partners.

    Parameters
    ----------
    body : Ellipsoid
        The body the probes are on.
    lats_rad : sequence of float, shape (3,)
        The three latitudes lat_0, lat_1, lat_2 [rad].
    rng : numpy.random.Generator
        Source of the three longitudes theta_k (one ``uniform`` call).
    names : sequence of str, optional
        Six site names, in probe order; "p1" ... "p6" when None.

    Returns
    -------
    list of Site
        The six sites, probe k at index k.

    Raises
    ------
    ValueError
        If ``lats_rad`` is not of shape (3,), ``names`` does not hold six names, or a
        latitude is outside [-pi/2, pi/2] or not finite.
    """
    lats = np.asarray(lats_rad, dtype=float)
    if lats.shape != (3,):
        raise ValueError(f"lats_rad must have shape (3,), got {lats.shape}")
    if names is None:
        names = [f"p{i + 1}" for i in range(6)]
    if len(names) != 6:
        raise ValueError(f"names must hold 6 names, got {len(names)}")
    theta = rng.uniform(0.0, 2.0 * math.pi, 3)
    lat_lon = [(lats[k], theta[k]) for k in range(3)]
    lat_lon += [(lats[(k + 1) % 3], theta[k] + math.pi) for k in range(3)]
    sites = []
    for name, (lat, lon) in zip(names, lat_lon, strict=True):
        lon_w = math.atan2(math.sin(lon), math.cos(lon))
        sites.append(site_from_latlon(body, name, float(lat), lon_w))
    return sites


def site_arrays(sites: Sequence[Site]) -> tuple[np.ndarray, np.ndarray]:
    """Positions (M, 3) [m] and outward unit normals (M, 3) of ``sites``, body frame.

    Parameters
    ----------
    sites : sequence of Site
        M sites (may be empty).

    Returns
    -------
    r_m : ndarray (M, 3)
        Positions [m], body frame.
    normals : ndarray (M, 3)
        Outward unit normals [-], body frame.
    """
    r = np.array([s.r_m for s in sites], dtype=float).reshape(-1, 3)
    n = np.array([s.normal for s in sites], dtype=float).reshape(-1, 3)
    return r, n


__all__ = ["Site", "site_from_latlon", "paper_layout", "site_arrays"]
