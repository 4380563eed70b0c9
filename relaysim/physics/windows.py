"""Contact windows: intervals where a site sees an orbiter above an elevation mask.

Windows are the intervals where g(t) = elevation(t) - mask > 0 (elevation from
:mod:`relaysim.physics.visibility`, orbiter positions from a trajectory in the body
frame). They are found as roots of g, not by polling:

1. g is sampled on a uniform bracketing grid of spacing ``step_s`` (one vectorised
   evaluation of the trajectory shared by all sites);
2. near misses: where the samples stay on one side of the mask but the discrete
   derivative changes sign (a local maximum of g below the mask, or a local minimum
   above it), the extremum is located by a vectorised golden-section search on the two
   neighbouring steps; if it crosses the mask, the two brackets around it are added;
3. every bracket (a sign change between neighbouring samples, or one of those two) is
   refined by a vectorised bisection (all brackets of all sites at once) to a bracket
   width <= ``tol_s``. A vectorised ITP search (interpolation, truncation and projection:
   superlinear on a smooth g) first narrows each sign change to tol_s / 8, so the
   bisection evaluates g only at the midpoints inside that: the same midpoints, about
   6 evaluations of g per bracket instead of 20.

The samples of g on the grid are computed for chunks of sites at a time (memory); the
brackets of all chunks are refined together, so the result does not depend on the chunks.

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


def _bisect(g, lo, hi, g_lo, g_hi, rising, tol_s):
    """Vectorised bisection of brackets [lo, hi] (C,) [s] where g changes sign, with the
    iterations that halve the widest to <= tol_s for all; returns the midpoints (C,).

    g_lo, g_hi (C,) are g at the ends: g(lo) <= 0 < g(hi) for ``rising`` brackets,
    g(lo) > 0 >= g(hi) otherwise; g(t (A,), sel (A,)) evaluates brackets sel. The result
    is plain bisection's, but g is evaluated at a midpoint only inside the sub-bracket
    [a, b] that :func:`_itp` narrowed first (the signs at a and b are evaluated, so a
    midpoint outside is on a's side or b's): for a smooth g about 6 evaluations per
    bracket, not 20; where interpolation cannot help, at most 5 more than bisection.
    """
    a, b = _itp(g, lo, hi, g_lo, g_hi, rising, ITP_EPS * tol_s)
    width = float(np.max(hi - lo)) if lo.size else 0.0
    n_iter = max(int(math.ceil(math.log2(max(width / tol_s, 1.0)))), 0)
    lo, hi = lo.copy(), hi.copy()
    for _ in range(n_iter):
        mid = 0.5 * (lo + hi)
        move_hi = mid >= b
        i = np.nonzero((mid > a) & (mid < b))[0]  # undecided: evaluate
        if i.size:
            up = (g(mid[i], i) > 0.0) == rising[i]
            move_hi[i] = up
            a[i], b[i] = np.where(up, a[i], mid[i]), np.where(up, mid[i], b[i])
        hi = np.where(move_hi, mid, hi)
        lo = np.where(move_hi, lo, mid)
    return 0.5 * (lo + hi)


ITP_EPS = 1.0 / 16.0
"""The ITP search of :func:`_bisect` narrows each bracket to 2 ITP_EPS tol_s."""


def _itp(g, lo, hi, g_lo, g_hi, rising, eps_s):
    """Vectorised ITP search (interpolate, truncate, project: Oliveira and Takahashi, ACM
    Trans. Math. Softw. 47, 2020) that narrows brackets [lo, hi] (C,) [s] of a sign
    change of g to [a, b] (C,) at most 2 eps_s [s] wide (up to rounding); returns (a, b).

    Arguments as :func:`_bisect`; the sides are kept as bisection keeps them (g = 0 is
    below the mask). At most one step more than bisection needs for 2 eps_s (ITP's
    n0 = 1; kappa1 = 0.05 / width, kappa2 = 2), superlinear for a smooth g; the truncation
    is at least eps_s / 2, so a converged estimate is straddled. Each step evaluates only
    the brackets that are still too wide.
    """
    a, b = lo.astype(float), hi.astype(float)  # copies
    sgn = np.where(rising, 1.0, -1.0)
    fa, fb = sgn * np.asarray(g_lo, dtype=float), sgn * np.asarray(g_hi, dtype=float)
    eps = float(eps_s)
    w0 = b - a
    n_max = np.ceil(np.log2(np.maximum(w0 / (2.0 * eps), 1.0))) + 1.0
    kappa1 = 0.05 / np.where(w0 > 0.0, w0, 1.0)
    act, k = np.nonzero(w0 > 2.0 * eps)[0], 0
    while act.size:
        aa, bb, fa_k, fb_k = a[act], b[act], fa[act], fb[act]
        w, mid, den = bb - aa, 0.5 * (aa + bb), fb_k - fa_k  # f = sgn g: f(a) <= 0 <= f(b)
        x_f = np.where(den > 0.0, (fb_k * aa - fa_k * bb) / np.where(den > 0.0, den, 1.0), mid)
        sigma = np.sign(mid - x_f)
        delta = np.maximum(kappa1[act] * w * w, 0.5 * eps)
        x_t = np.where(delta <= np.abs(mid - x_f), x_f + sigma * delta, mid)  # truncate
        r = eps * np.exp2(n_max[act] - k) - 0.5 * w  # project onto [mid - r, mid + r]
        x = np.clip(np.where(np.abs(x_t - mid) <= r, x_t, mid - sigma * r), aa, bb)
        gx = g(x, act)
        to_hi = (gx > 0.0) == rising[act]
        b[act], fb[act] = np.where(to_hi, x, bb), np.where(to_hi, sgn[act] * gx, fb_k)
        a[act], fa[act] = np.where(to_hi, aa, x), np.where(to_hi, fa_k, sgn[act] * gx)
        k += 1
        act = act[(b[act] - a[act] > 2.0 * eps) & (k < n_max[act])]  # (rounding: stop at n_max)
    return a, b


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


GRID_CHUNK_ELEMENTS = 1_000_000
"""Sites x bracketing samples evaluated at once by :func:`find_windows_many` (memory:
about 15 bytes each at the peak, the float64 samples of g and a few boolean masks)."""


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
    traj.t_end_s ends there. Edges are accurate to tol_s [s].
    The orbiter is evaluated once on the bracketing grid; g is sampled there for chunks of
    at most ``chunk_elements`` (sites x samples), so memory stays bounded for many sites,
    and the result does not depend on the chunks.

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
    r_grid, sin_mask = pos_fn(t), math.sin(mask_rad)
    per_chunk = max(int(chunk_elements) // t.size, 1)
    chunks = [
        _scan_grid(t, r_grid, r_sites[k : k + per_chunk], normals[k : k + per_chunk], sin_mask, k)
        for k in range(0, n_sites, per_chunk)
    ]
    (site_of, lo, hi, g_lo, g_hi, rising), (cm, a, b, g_a, g_b, peak), (open0, open1) = (
        [np.concatenate(x) for x in zip(*part, strict=True)] for part in zip(*chunks, strict=True)
    )
    if cm.size:  # near misses: maximise sign * g between the samples
        sign = np.where(peak, 1.0, -1.0)

        def f(tt, cm=cm, sign=sign):
            return sign * _h_pairs(pos_fn(tt), r_sites, normals, cm, sin_mask)

        t_ext, f_ext = _golden_max(f, a, b, min(tol_s, 1e-3))
        hit = f_ext > 0.0  # it crosses the mask: brackets [a, t_ext] and [t_ext, b]
        cm, a, b, g_a, g_b, peak, t_ext, g_ext = (
            x[hit] for x in (cm, a, b, g_a, g_b, peak, t_ext, sign * f_ext)
        )
        site_of, lo, hi, g_lo, g_hi, rising = (
            np.concatenate(x)
            for x in (
                (site_of, cm, cm), (lo, a, t_ext), (hi, t_ext, b),
                (g_lo, g_a, g_ext), (g_hi, g_ext, g_b), (rising, peak, ~peak),
            )
        )  # fmt: skip

    def g(tt, sel):
        return _h_pairs(pos_fn(tt), r_sites, normals, site_of[sel], sin_mask)

    roots = _bisect(g, lo, hi, g_lo, g_hi, rising, tol_s)
    # per site (grouped by one sort): starts and ends, with the grid's open ends
    order = np.lexsort((roots, site_of))
    bounds = np.searchsorted(site_of[order], np.arange(n_sites + 1))
    out = []
    for m in range(n_sites):
        sel = order[bounds[m] : bounds[m + 1]]
        starts, ends = roots[sel[rising[sel]]], roots[sel[~rising[sel]]]
        if open0[m]:
            starts = np.concatenate([[t0], starts])
        if open1[m]:
            ends = np.concatenate([ends, [t1]])
        out.append(_pair_edges(starts, ends))
    return out


def _scan_grid(t, r_grid, r_sites, normals, sin_mask, m0):
    """The brackets and near-miss candidates on the grid t (N+1,) [s] of sites m0, m0 + 1,
    ... with positions r_sites, normals (M, 3), the orbiter at r_grid (N+1, 3) [m].

    Returns (site, lo, hi, g_lo, g_hi, rising) of the sign changes, (site, a, b, g_a,
    g_b, peak) of the near misses (bracket [a, b] around sample j: a maximum of g below
    the mask, or a minimum above it) and (open at t[0], open at t[N]) per site.
    """
    n = t.size - 1
    g = _h_grid(r_grid, r_sites, normals, sin_mask)  # (M, N+1), sign of el - mask
    pos = g > 0.0
    m, i = np.nonzero(pos[:, :-1] != pos[:, 1:])
    changes = (m + m0, t[i], t[i + 1], g[m, i], g[m, i + 1], ~pos[m, i])
    # extrema of the samples: dg changes sign at j (one-sided at the ends, where the
    # missing difference counts as 0); a peak below the mask or a trough above it
    up = g[:, 1:] > g[:, :-1]  # dg > 0, elementwise as np.diff(g) > 0
    down = g[:, 1:] < g[:, :-1]
    inner = up[:, :-1] & ~up[:, 1:]  # dg_j-1 > 0 >= dg_j
    inner &= ~pos[:, 1:-1]
    trough = down[:, :-1] & ~down[:, 1:]
    trough &= pos[:, 1:-1]
    inner |= trough
    del trough
    first = np.where(pos[:, 0], ~down[:, 0], ~up[:, 0])
    last = np.where(pos[:, -1], ~up[:, -1], ~down[:, -1])
    cm, cj = np.nonzero(inner)
    e0, e1 = np.nonzero(first)[0], np.nonzero(last)[0]
    cm = np.concatenate([cm, e0, e1])
    cj = np.concatenate([cj + 1, np.zeros_like(e0), np.full_like(e1, n)])
    ja, jb = np.maximum(cj - 1, 0), np.minimum(cj + 1, n)
    near = (cm + m0, t[ja], t[jb], g[cm, ja], g[cm, jb], ~pos[cm, cj])
    return changes, near, (pos[:, 0].copy(), pos[:, -1].copy())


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
