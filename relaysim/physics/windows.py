"""Contact windows: intervals where a site sees an orbiter above an elevation mask.

Windows are the intervals where g(t) = elevation(t) - mask > 0 (elevation from
:mod:`relaysim.physics.visibility`, orbiter positions from a trajectory in the body
frame). They are found as roots of g, not by polling:

1. g is sampled on a uniform bracketing grid of spacing ``step_s`` (one vectorised
   evaluation of the trajectory shared by all sites);
2. every sign change between neighbouring samples is refined by a vectorised bisection
   (all brackets of all sites at once) to a bracket width <= ``tol_s``;
3. near misses: where the samples stay on one side of the mask but the discrete
   derivative changes sign (a local maximum of g below the mask, or a local minimum
   above it), the extremum is located by a vectorised golden-section search on the two
   neighbouring steps; if it crosses the mask, the two roots around it are added.

Why no window is skipped: assume g has at most one extremum in any interval of length
2 step_s (the default step is 1/200 of the shortest of the spin period and the
trajectory's local orbital periods, while elevation extrema come once or twice per
synodic revolution). A window lying entirely between two samples t_i, t_i+1 with
g(t_i), g(t_i+1) <= 0 needs a maximum m in (t_i, t_i+1), and g then rises on
[t_i-1, m] and falls on [m, t_i+2]; so the sampled differences satisfy
g_i - g_i-1 > 0 and g_i+2 - g_i+1 < 0, and the discrete derivative changes sign at
sample i or i+1, whose bracket [t_j-1, t_j+1] contains m. The same holds for a gap
hidden inside a window (minimum above the mask), and at the ends of the grid the
one-sided brackets are searched too.

Trajectories are anything with ``position(t_s) -> (N, 3)`` [m, body frame], ``t0_s``,
``t_end_s`` and ``omega_rad_s``; the default step also uses ``y_nodes`` (N, 6)
[m, m/s, body frame] when present. A :class:`~relaysim.physics.trajectory.Trajectory`
backed by scipy's DOP853 dense output is evaluated by a vectorised polynomial
evaluator (same polynomials, no per-segment Python loop).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .surface import Site, site_arrays
from .window_grid import _h_grid, _h_pairs, bracket_grid_s, position_evaluator

_GOLD = 0.5 * (math.sqrt(5.0) - 1.0)


def _bisect(g, lo, hi, rising, tol_s):
    """Vectorised bisection of brackets [lo, hi] (C,) where g changes sign; midpoints."""
    lo, hi = lo.copy(), hi.copy()
    width = float(np.max(hi - lo)) if lo.size else 0.0
    n_iter = max(int(math.ceil(math.log2(max(width / tol_s, 1.0)))), 0)
    for _ in range(n_iter):
        mid = 0.5 * (lo + hi)
        up = g(mid) > 0.0
        move_hi = up == rising
        hi = np.where(move_hi, mid, hi)
        lo = np.where(move_hi, lo, mid)
    return 0.5 * (lo + hi)


def _golden_max(f, a, b, tol_s):
    """Vectorised golden-section maximisation of f on [a, b] (C,); returns (t, f(t))."""
    a, b = a.copy(), b.copy()
    c = b - _GOLD * (b - a)
    d = a + _GOLD * (b - a)
    fc, fd = f(c), f(d)
    width = float(np.max(b - a)) if a.size else 0.0
    n_iter = max(int(math.ceil(math.log(max(width / tol_s, 1.0)) / -math.log(_GOLD))), 0)
    for _ in range(n_iter):
        left = fc > fd  # maximum in [a, d]: b <- d, d <- c; else a <- c, c <- d
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        c_keep, fc_keep = c, fc
        c = np.where(left, b - _GOLD * (b - a), d)
        d = np.where(left, c_keep, a + _GOLD * (b - a))
        f_new = f(np.where(left, c, d))
        fc, fd = np.where(left, f_new, fd), np.where(left, fc_keep, f_new)
    t = 0.5 * (a + b)
    return t, f(t)


GRID_CHUNK_ELEMENTS = 4_000_000
"""Sites x bracketing samples evaluated at once by :func:`find_windows_many` (memory)."""


def find_windows_many(
    traj,
    sites: Sequence[Site],
    mask_rad: float = 0.0,
    step_s: float | None = None,
    tol_s: float = 1e-4,
    chunk_elements: int = GRID_CHUNK_ELEMENTS,
) -> list[np.ndarray]:
    """Contact windows of every site with one orbiter trajectory.

    Returns one array (K, 2) of [start_s, end_s] per site (sorted, disjoint), where
    elevation - mask_rad > 0. A window open at traj.t0_s starts there; one open at
    traj.t_end_s ends there. Edges are accurate to tol_s [s]. The orbiter is evaluated
    once on the bracketing grid; sites are processed in chunks of at most
    ``chunk_elements`` (sites x samples), so memory stays bounded for many sites.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame], ``t0_s``, ``t_end_s``,
        ``omega_rad_s``; ``y_nodes`` (N, 6) and ``t_nodes_s`` (N,) are used when present.
    sites : sequence of Site
        The M sites (body frame).
    mask_rad : float, default 0.0
        Elevation mask [rad], in (-pi/2, pi/2).
    step_s : float, optional
        Bracketing step [s]; None for the adaptive grid of :func:`bracket_grid_s`.
    tol_s : float, default 1e-4
        Accuracy of the window edges [s], > 0.
    chunk_elements : int, default GRID_CHUNK_ELEMENTS
        Sites x samples evaluated at once.

    Returns
    -------
    list of ndarray (K_m, 2)
        Per site, in order, the windows [start_s, end_s] [s]; empty (0, 2) arrays for a
        trajectory of zero length, an empty list for no sites.

    Raises
    ------
    ValueError
        If tol_s is not > 0, mask_rad is not in (-pi/2, pi/2), or a step is not > 0.
    """
    if not tol_s > 0.0:
        raise ValueError(f"tol_s must be > 0, got {tol_s}")
    if not abs(mask_rad) < math.pi / 2.0:
        raise ValueError(f"mask_rad must lie in (-pi/2, pi/2), got {mask_rad}")
    pos_fn = position_evaluator(traj)
    t0, t1 = float(traj.t0_s), float(traj.t_end_s)
    r_sites, normals = site_arrays(sites)
    n_sites = len(sites)
    if n_sites == 0:
        return []
    if not t1 > t0:
        return [np.empty((0, 2)) for _ in range(n_sites)]
    t = bracket_grid_s(traj, step_s)
    r_grid = pos_fn(t)
    per_chunk = max(int(chunk_elements) // t.size, 1)
    out = []
    for k in range(0, n_sites, per_chunk):
        c = slice(k, k + per_chunk)
        out += _windows_chunk(pos_fn, t, r_grid, r_sites[c], normals[c], mask_rad, tol_s, (t0, t1))
    return out


def _windows_chunk(pos_fn, t, r_grid, r_sites, normals, mask_rad, tol_s, t_span_s):
    """:func:`find_windows_many` for sites r_sites, normals (M, 3) on the grid t (N+1,)
    [s] over t_span_s = (t0_s, t_end_s), with orbiter positions r_grid (N+1, 3) [m]."""
    n_sites, n = len(r_sites), t.size - 1
    sin_mask = math.sin(mask_rad)
    g_grid = _h_grid(r_grid, r_sites, normals, sin_mask)  # (M, N+1), sign of el - mask
    pos = g_grid > 0.0

    # 1. sign changes between samples
    m_idx, i_idx = np.nonzero(pos[:, :-1] != pos[:, 1:])
    lo, hi, site_of, rising = t[i_idx], t[i_idx + 1], m_idx, ~pos[m_idx, i_idx]

    # 2. near misses: extremum of g between samples on one side of the mask
    dg = np.diff(g_grid, axis=1)
    d_left = np.concatenate([np.zeros((n_sites, 1)), dg], axis=1)
    d_right = np.concatenate([dg, np.zeros((n_sites, 1))], axis=1)
    peak = (d_left >= 0.0) & (d_right <= 0.0) & ~pos
    trough = (d_left <= 0.0) & (d_right >= 0.0) & pos
    peak[:, 1:-1] &= d_left[:, 1:-1] > 0.0
    trough[:, 1:-1] &= d_left[:, 1:-1] < 0.0
    del g_grid, dg, d_left, d_right
    cm, cj = np.nonzero(peak | trough)
    if cm.size:
        sign = np.where(pos[cm, cj], -1.0, 1.0)  # maximise sign * g
        a = t[np.maximum(cj - 1, 0)]
        b = t[np.minimum(cj + 1, n)]

        def f(tt, cm=cm, sign=sign):
            return sign * _h_pairs(pos_fn(tt), r_sites, normals, cm, sin_mask)

        t_ext, f_ext = _golden_max(f, a, b, min(tol_s, 1e-3))
        hit = f_ext > 0.0
        cm, a, b, t_ext, peak_hit = cm[hit], a[hit], b[hit], t_ext[hit], sign[hit] > 0
        lo = np.concatenate([lo, a, t_ext])
        hi = np.concatenate([hi, t_ext, b])
        site_of = np.concatenate([site_of, cm, cm])
        rising = np.concatenate([rising, peak_hit, ~peak_hit])

    # 3. refine all brackets at once
    roots = _bisect(
        lambda tt: _h_pairs(pos_fn(tt), r_sites, normals, site_of, sin_mask),
        lo,
        hi,
        rising,
        tol_s,
    )
    # 4. per site (grouped by one sort): starts and ends, with the grid's open ends
    order = np.lexsort((roots, site_of))
    bounds = np.searchsorted(site_of[order], np.arange(n_sites + 1))
    out = []
    for m in range(n_sites):
        sel = order[bounds[m] : bounds[m + 1]]
        starts, ends = roots[sel[rising[sel]]], roots[sel[~rising[sel]]]
        if pos[m, 0]:
            starts = np.concatenate([[t_span_s[0]], starts])
        if pos[m, -1]:
            ends = np.concatenate([ends, [t_span_s[1]]])
        out.append(_pair_edges(starts, ends))
    return out


def _pair_edges(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Pair sorted window starts with ends into (K, 2), dropping empty windows."""
    if starts.size != ends.size:  # degenerate grazing case: walk the merged events
        ev = sorted([(x, 1) for x in starts] + [(x, -1) for x in ends])
        w, open_at = [], None
        for x, kind in ev:
            if kind == 1 and open_at is None:
                open_at = x
            elif kind == -1 and open_at is not None:
                w.append((open_at, x))
                open_at = None
        win = np.array(w, dtype=float).reshape(-1, 2)
    else:
        win = np.column_stack([starts, ends]) if starts.size else np.empty((0, 2))
    return win[win[:, 1] > win[:, 0]]


def find_windows(
    traj, site: Site, mask_rad: float = 0.0, step_s: float | None = None, tol_s: float = 1e-4
) -> np.ndarray:
    """Contact windows (K, 2) [start_s, end_s] of one site; see :func:`find_windows_many`.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame], ``t0_s``, ``t_end_s``,
        ``omega_rad_s``; ``y_nodes`` (N, 6) and ``t_nodes_s`` (N,) are used when present.
    site : Site
        The site (body frame).
    mask_rad : float, default 0.0
        Elevation mask [rad], in (-pi/2, pi/2).
    step_s : float, optional
        Bracketing step [s]; None for the adaptive grid.
    tol_s : float, default 1e-4
        Accuracy of the window edges [s], > 0.

    Returns
    -------
    ndarray (K, 2)
        Sorted, disjoint windows [start_s, end_s] [s].

    Raises
    ------
    ValueError
        As :func:`find_windows_many`.
    """
    return find_windows_many(traj, [site], mask_rad, step_s, tol_s)[0]


__all__ = [
    "find_windows",
    "find_windows_many",
]
