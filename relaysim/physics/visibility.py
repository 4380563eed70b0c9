"""Line of sight between surface sites, orbiters and the body.

All positions are body-frame (rotating) vectors in metres.

- :func:`elevation_rad`: elevation of an orbiter above a site's local tangent plane,
  asin(n_hat . (r_o - r_p) / |r_o - r_p|). On a convex body the orbiter is visible
  exactly when the elevation is positive (design.md, "Visibility").
- :func:`segment_clear`: the general occlusion test (the open segment p -> q misses the
  ellipsoid interior), used to validate the elevation test, for probe-to-probe line of
  sight, and for non-convex shapes later.
- :func:`visible_site_pairs`: every pair of sites with a clear line of sight, in time
  linear in the number of sites on the convex ellipsoid (what ``sites.csv`` reports).
"""

from __future__ import annotations

import numpy as np

from .body import Ellipsoid
from .surface import Site


def elevation_rad(site: Site, r_orbiter_m: np.ndarray) -> np.ndarray:
    """Elevation [rad] of body-frame points r_orbiter_m (N, 3) or (3,) [m] seen from site.

    Returns (N,) or a scalar array: asin(n_hat . (r_o - r_p) / |r_o - r_p|), in
    [-pi/2, pi/2]. Points at the site itself give nan.

    Parameters
    ----------
    site : Site
        The observing site (position and outward normal, body frame).
    r_orbiter_m : array_like (N, 3) or (3,)
        Points [m], body frame.

    Returns
    -------
    ndarray (N,) or 0-d ndarray
        Elevation above the site's tangent plane [rad].
    """
    return elevation_many_rad(site.r_m[None, :], site.normal[None, :], r_orbiter_m)[0]


def elevation_many_rad(
    r_sites_m: np.ndarray, normals: np.ndarray, r_orbiter_m: np.ndarray
) -> np.ndarray:
    """Elevations [rad] of points r_orbiter_m (N, 3) from M sites at once.

    r_sites_m (M, 3) [m] and normals (M, 3) unit outward normals, body frame.
    Returns (M, N) (or (M,) for a single point (3,)).

    Parameters
    ----------
    r_sites_m : ndarray (M, 3)
        Site positions [m], body frame.
    normals : ndarray (M, 3)
        Outward unit normals of the sites [-], body frame.
    r_orbiter_m : array_like (N, 3) or (3,)
        Points [m], body frame.

    Returns
    -------
    ndarray (M, N) or (M,)
        Elevation [rad] in [-pi/2, pi/2] of each point from each site; nan for a point
        at a site.
    """
    r_o = np.asarray(r_orbiter_m, dtype=float)
    d = r_o[None, ...] - r_sites_m.reshape((-1,) + (1,) * (r_o.ndim - 1) + (3,))
    nn = normals.reshape(d.shape[:1] + (1,) * (r_o.ndim - 1) + (3,))
    rng = np.linalg.norm(d, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.sum(d * nn, axis=-1) / rng
    return np.arcsin(np.clip(s, -1.0, 1.0))


def segment_clear(
    body: Ellipsoid, p_m: np.ndarray, q_m: np.ndarray, surface_tol_m: float = 1e-3
) -> np.ndarray:
    """True where the open segment p -> q does not pass through the ellipsoid interior.

    p_m, q_m: body-frame points (N, 3) or (3,) [m]. Returns bool (N,) (or a scalar).

    In scaled coordinates P = p / (a, b, c), Q = q / (a, b, c), the shape function along
    the segment p + s (q - p) is the quadratic f(s) = A s^2 + 2 B s + C0, with
    A = |Q - P|^2, f(0) = C0 = |P|^2 - 1, f(1) = C1 = |Q|^2 - 1; the segment enters the
    interior when min over 0 < s < 1 of f(s) < 0. An endpoint within ``surface_tol_m``
    of the surface (|f| <= 2 surface_tol_m / a, i.e. a height of at most surface_tol_m)
    is snapped onto it (f = 0 there), so a segment that leaves a surface point outward
    (or tangentially) is clear and one that leaves it inward is blocked, without a
    band of grazing directions decided by round-off. A segment from a surface site is
    then blocked exactly when the other end is below the site's tangent plane (for
    an endpoint on the surface, B has the sign of n_hat . (q - p)). The chord between
    two distinct surface points of an ellipsoid always passes through the interior.

    Parameters
    ----------
    body : Ellipsoid
        The occluding body.
    p_m, q_m : array_like (N, 3) or (3,)
        Segment endpoints [m], body frame (broadcast against each other).
    surface_tol_m : float, default 1e-3
        Endpoints within this height of the surface are snapped onto it [m].

    Returns
    -------
    ndarray of bool (N,) or 0-d
        True where the segment is clear of the interior.
    """
    axes = body.semi_axes_m
    p = np.asarray(p_m, dtype=float) / axes
    q = np.asarray(q_m, dtype=float) / axes
    d = q - p
    a_coef = np.sum(d * d, axis=-1)
    f0 = np.sum(p * p, axis=-1) - 1.0
    f1 = np.sum(q * q, axis=-1) - 1.0
    tol = 2.0 * surface_tol_m / body.a_m
    f0 = np.where(np.abs(f0) <= tol, 0.0, f0)
    f1 = np.where(np.abs(f1) <= tol, 0.0, f1)
    # f(s) = A s^2 + 2 B s + f0 with f(1) = f1  =>  B = (f1 - f0 - A) / 2
    b_coef = 0.5 * (f1 - f0 - a_coef)
    with np.errstate(invalid="ignore", divide="ignore"):
        s_star = np.where(a_coef > 0.0, -b_coef / a_coef, 0.0)
    inner = (s_star > 0.0) & (s_star < 1.0)
    f_min = np.where(inner, f0 + b_coef * s_star, np.minimum(f0, f1))
    # an endpoint strictly inside the body makes the open segment start inside
    blocked = (f_min < 0.0) | (f0 < 0.0) | (f1 < 0.0)
    return ~blocked


def on_surface(body: Ellipsoid, r_m: np.ndarray, surface_tol_m: float = 1e-3) -> np.ndarray:
    """True where body-frame points r_m (N, 3) [m] lie within surface_tol_m of the surface.

    The band is the one :func:`segment_clear` snaps onto the surface:
    |x^2/a^2 + y^2/b^2 + z^2/c^2 - 1| <= 2 surface_tol_m / a.

    Parameters
    ----------
    body : Ellipsoid
        The body.
    r_m : array_like (N, 3) or (3,)
        Points [m], body frame (a single point is treated as (1, 3)).
    surface_tol_m : float, default 1e-3
        Height tolerance [m].

    Returns
    -------
    ndarray of bool (N,)
        True for points in the band.
    """
    f = np.sum((np.asarray(r_m, dtype=float).reshape(-1, 3) / body.semi_axes_m) ** 2, axis=1)
    return np.abs(f - 1.0) <= 2.0 * surface_tol_m / body.a_m


def visible_site_pairs(
    body: Ellipsoid,
    r_sites_m: np.ndarray,
    surface_tol_m: float = 1e-3,
    chunk_pairs: int = 1_000_000,
) -> np.ndarray:
    """Index pairs (K, 2), i < j, of the sites r_sites_m (M, 3) [m] with a clear line of sight.

    Line of sight as :func:`segment_clear`; pairs sorted by (i, j).

    Cost O(M log M) plus the output when every site is on the surface: the
    chord between two surface points f(P) = f(Q) = 0 has min f = -|Q - P|^2 / 4 < 0 at
    its midpoint, so on the convex ellipsoid only sites at the same scaled position see
    each other, and those are found by grouping equal rows. Otherwise (a site above or
    below the surface) every pair is tested by :func:`segment_clear`, ``chunk_pairs`` at
    a time (quadratic time, memory bounded).

    Parameters
    ----------
    body : Ellipsoid
        The occluding body.
    r_sites_m : array_like (M, 3)
        Site positions [m], body frame.
    surface_tol_m : float, default 1e-3
        Surface snapping tolerance [m] (as :func:`segment_clear`).
    chunk_pairs : int, default 1_000_000
        Pairs tested per call in the general (off-surface) case.

    Returns
    -------
    ndarray of int64 (K, 2)
        Site index pairs (i, j), i < j, sorted; (0, 2) when fewer than two sites.
    """
    r = np.asarray(r_sites_m, dtype=float).reshape(-1, 3)
    m = len(r)
    if m < 2:
        return np.empty((0, 2), dtype=np.int64)
    if np.all(on_surface(body, r, surface_tol_m)):
        # rows as segment_clear scales them (+ 0.0 turns -0.0 into 0.0)
        _, inverse, counts = np.unique(
            r / body.semi_axes_m + 0.0, axis=0, return_inverse=True, return_counts=True
        )
        order = np.argsort(inverse.reshape(-1), kind="stable")
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        pairs = []
        for g in np.flatnonzero(counts > 1):  # only groups of coincident sites
            members = order[starts[g] : starts[g] + counts[g]]
            i, j = np.triu_indices(len(members), k=1)
            pairs.append(np.column_stack([members[i], members[j]]))
        out = np.concatenate(pairs) if pairs else np.empty((0, 2), dtype=np.int64)
    else:
        i_all, j_all = np.triu_indices(m, k=1)
        keep = []
        for k0 in range(0, i_all.size, chunk_pairs):
            i, j = i_all[k0 : k0 + chunk_pairs], j_all[k0 : k0 + chunk_pairs]
            clear = segment_clear(body, r[i], r[j], surface_tol_m)
            keep.append(np.column_stack([i[clear], j[clear]]))
        out = np.concatenate(keep)
    out = out.astype(np.int64).reshape(-1, 2)
    return out[np.lexsort((out[:, 1], out[:, 0]))]


def sites_see_each_other(body: Ellipsoid, site_a: Site, site_b: Site) -> bool:
    """Direct probe-to-probe line of sight over the body (no mask, no terrain).

    On the convex ellipsoid this is False for any two distinct sites (the chord passes
    through the interior) and True for coincident sites; kept as the general test.

    Parameters
    ----------
    body : Ellipsoid
        The occluding body.
    site_a, site_b : Site
        The two sites.

    Returns
    -------
    bool
        Whether the segment between them is clear (:func:`segment_clear`, default
        tolerance).
    """
    return bool(segment_clear(body, site_a.r_m, site_b.r_m))


__all__ = [
    "elevation_rad",
    "elevation_many_rad",
    "segment_clear",
    "sites_see_each_other",
    "on_surface",
    "visible_site_pairs",
]
