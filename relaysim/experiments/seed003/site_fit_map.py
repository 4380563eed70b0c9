"""The visibility map of seed 003's site fits: the visible fraction over the whole surface.

For one orbiter trajectory, the fraction of the time each point of a latitude x longitude
grid sees the orbiter, from uniformly time-sampled positions (:func:`sampled_fraction`,
chunked over sites), interpolated by a bicubic spline periodic in longitude
(:class:`VisibilityMap`). :mod:`relaysim.experiments.seed003.site_fit` fits the probe
layout on it. Latitudes and longitudes are degrees at the map's interface, radians in
:func:`surface_points` and :func:`sampled_fraction`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import RectBivariateSpline

from ...physics.body import Ellipsoid

LAT_BOUNDS_DEG = (-90.0, 90.0)
PAD = 3
"""Longitude columns copied on each side of the grid so the spline is periodic."""


def surface_points(body: Ellipsoid, lat_rad: np.ndarray, lon_rad: np.ndarray):
    """Body-frame positions and outward unit normals of surface sites, vectorised
    :func:`~relaysim.physics.surface.site_from_latlon`.

    Parameters
    ----------
    body : Ellipsoid
        The body.
    lat_rad, lon_rad : numpy.ndarray
        Planetocentric latitudes and longitudes [rad], any shape; flattened to (M,).

    Returns
    -------
    r_m : numpy.ndarray
        (M, 3) positions on the ellipsoid [m].
    normals : numpy.ndarray
        (M, 3) outward unit normals.
    """
    lat = np.asarray(lat_rad, dtype=float).ravel()
    lon = np.asarray(lon_rad, dtype=float).ravel()
    u = np.column_stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
    axes = body.semi_axes_m
    r = u / np.sqrt(np.sum((u / axes) ** 2, axis=1))[:, None]
    g = r / axes**2
    return r, g / np.linalg.norm(g, axis=1)[:, None]


def sampled_fraction(
    r_orbiter_m: np.ndarray,
    r_sites_m: np.ndarray,
    normals: np.ndarray,
    mask_rad: float = 0.0,
    chunk_elements: int = 500_000,
) -> np.ndarray:
    """Fraction of the orbiter positions (N, 3) [m] seen above ``mask_rad`` from each
    site (M, 3) [m] with outward normals (M, 3); returns (M,).

    Visible when n . r_o - n . r_p > sin(mask) |r_o - r_p|, evaluated in single
    precision for chunks of sites (at most ``chunk_elements`` sites x samples at once,
    cache-sized) by broadcasting, not a BLAS product: a K = 3 product gains nothing from
    BLAS, whose threads oversubscribe the cores under a process pool. Positions are
    scaled by the largest site radius first, so float32 resolves the plane test to about
    1e-7 of the body's size.

    Parameters
    ----------
    r_orbiter_m : numpy.ndarray
        (N, 3) orbiter positions, body frame [m].
    r_sites_m : numpy.ndarray
        (M, 3) site positions [m].
    normals : numpy.ndarray
        (M, 3) the sites' outward unit normals.
    mask_rad : float, default 0.0
        Elevation mask [rad].
    chunk_elements : int, default 500000
        At most this many sites x samples are evaluated at once.

    Returns
    -------
    numpy.ndarray
        (M,) fraction of the N positions each site sees.
    """
    scale = float(np.max(np.linalg.norm(r_sites_m, axis=1))) if len(r_sites_m) else 1.0
    ro = np.ascontiguousarray((np.asarray(r_orbiter_m, dtype=float) / scale).T, np.float32)
    p = np.asarray(r_sites_m, dtype=float) / scale
    n = np.asarray(normals, dtype=float)
    c = np.einsum("ij,ij->i", n, p).astype(np.float32)
    n32, p32 = n.astype(np.float32), p.astype(np.float32)
    s = np.float32(math.sin(mask_rad))
    ro2 = np.einsum("ij,ij->j", ro, ro)[None, :]
    per = max(int(chunk_elements) // max(ro.shape[1], 1), 1)
    out = np.empty(len(p))
    for k in range(0, len(p), per):
        sl = slice(k, k + per)
        up = _dot3(n32[sl], ro)
        if s != 0.0:
            q = p32[sl]
            d2 = ro2 - 2.0 * _dot3(q, ro) + np.einsum("ij,ij->i", q, q)[:, None]
            up -= s * np.sqrt(np.maximum(d2, 0.0))
        out[sl] = np.count_nonzero(up > c[sl, None], axis=1) / ro.shape[1]
    return out


def _dot3(a: np.ndarray, b_t: np.ndarray) -> np.ndarray:
    """a (M, 3) times b_t (3, N) -> (M, N), by three broadcast multiply-adds."""
    out = a[:, 0:1] * b_t[0]
    out += a[:, 1:2] * b_t[1]
    out += a[:, 2:3] * b_t[2]
    return out


def sample_positions(traj, n_samples: int) -> np.ndarray:
    """Orbiter positions (n_samples, 3) [m] at the midpoints of n_samples equal steps."""
    t0, t1 = float(traj.t0_s), float(traj.t_end_s)
    t = t0 + (np.arange(n_samples) + 0.5) * (t1 - t0) / n_samples
    return np.asarray(traj.position(t)).reshape(-1, 3)


@dataclass(frozen=True)
class VisibilityMap:
    """Visible fraction on a grid; callable on (lat_deg, lon_deg) [deg], broadcast together.

    Parameters
    ----------
    lat_deg : numpy.ndarray
        (L,) grid latitudes [deg].
    lon_deg : numpy.ndarray
        (K,) grid longitudes [deg], uniform in [0, 360).
    fraction : numpy.ndarray
        (L, K) visible fraction at the grid points.
    n_samples : int
        Time samples the fractions were computed from.
    spline : scipy.interpolate.RectBivariateSpline
        Bicubic interpolant of ``fraction``, padded in longitude so it is periodic.
    """

    lat_deg: np.ndarray
    lon_deg: np.ndarray
    fraction: np.ndarray
    n_samples: int
    spline: RectBivariateSpline

    def __call__(self, lat_deg, lon_deg) -> np.ndarray:
        """Interpolated fraction at sites lat_deg, lon_deg [deg] (broadcast together)."""
        lat, lon = np.broadcast_arrays(np.asarray(lat_deg, float), np.asarray(lon_deg, float))
        lat = np.clip(lat, *LAT_BOUNDS_DEG)
        return self.spline.ev(lat.ravel(), lon.ravel() % 360.0).reshape(lat.shape)


def visibility_map(
    traj,
    body: Ellipsoid,
    mask_rad: float = 0.0,
    step_deg: float = 2.0,
    n_samples: int = 16384,
) -> VisibilityMap:
    """The visible fraction on a ``step_deg`` grid (poles included), see :class:`VisibilityMap`.

    Parameters
    ----------
    traj : Trajectory
        The orbiter's trajectory.
    body : Ellipsoid
        The body.
    mask_rad : float, default 0.0
        Elevation mask [rad].
    step_deg : float, default 2.0
        Grid step in latitude and longitude [deg].
    n_samples : int, default 16384
        Orbiter positions, at the midpoints of equal time steps over the trajectory.

    Returns
    -------
    VisibilityMap
        The grid, its fractions and the spline.
    """
    lat = np.linspace(-90.0, 90.0, int(round(180.0 / step_deg)) + 1)
    lon = np.arange(0.0, 360.0, 360.0 / int(round(360.0 / step_deg)))
    la, lo = np.meshgrid(np.radians(lat), np.radians(lon), indexing="ij")
    r, n = surface_points(body, la, lo)
    frac = sampled_fraction(sample_positions(traj, n_samples), r, n, mask_rad)
    frac = frac.reshape(la.shape)
    step = lon[1] - lon[0]
    lon_pad = np.concatenate([lon[-PAD:] - 360.0, lon, lon[:PAD] + 360.0])
    f_pad = np.concatenate([frac[:, -PAD:], frac, frac[:, :PAD]], axis=1)
    spline = RectBivariateSpline(lat, lon_pad, f_pad, kx=3, ky=3, s=0)
    assert abs(step * len(lon) - 360.0) < 1e-9
    return VisibilityMap(lat, lon, frac, int(n_samples), spline)


__all__ = [
    "VisibilityMap",
    "sampled_fraction",
    "surface_points",
    "visibility_map",
]
