"""Statistics of contact windows: visible fraction, window lengths and gaps, and the
range, altitude and radius of the orbiter while it is visible.

The windows come from :mod:`relaysim.physics.windows`; the statistics sample the
trajectory inside each window (vectorised over all windows of many sites) and refine the
range extremes by golden-section search.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .body import Ellipsoid
from .surface import Site, site_arrays
from .window_grid import position_evaluator
from .windows import _golden_max


@dataclass(frozen=True)
class WindowStats:
    """Contact statistics of one (orbiter, site) pair over ``duration_s``.

    Ranges are orbiter-site distances [m]; altitudes are the orbiter's radial height
    above the surface (Ellipsoid.altitude_approx_m) [m]; radii its distance from the
    centre [m]; "visible" statistics are time-weighted over the windows (nan when there
    are none; altitudes nan when no body is given).

    Parameters
    ----------
    visible_fraction : float
        Total window length / duration_s (0 without windows).
    n_windows : int
        Number of windows.
    mean_window_s, max_window_s : float
        Mean and longest window length [s].
    max_gap_s : float
        Longest time without contact [s], including before the first and after the last
        window (duration_s without windows).
    mean_range_visible_m, min_range_visible_m, max_range_visible_m : float
        Orbiter-site distance while visible [m].
    mean_altitude_visible_m, min_altitude_visible_m, max_altitude_visible_m : float
        Orbiter's radial altitude while visible [m].
    mean_radius_visible_m : float
        Orbiter's mean distance from the centre while visible [m].
    """

    visible_fraction: float
    n_windows: int
    mean_window_s: float
    max_window_s: float
    max_gap_s: float
    mean_range_visible_m: float
    min_range_visible_m: float
    max_range_visible_m: float
    mean_altitude_visible_m: float
    min_altitude_visible_m: float
    max_altitude_visible_m: float
    mean_radius_visible_m: float


def _window_samples(windows: np.ndarray, n: int = 64):
    """n + 1 equally spaced times in each window (K, 2), vectorised.

    Returns (t (K, n+1), trapezoid weights (K, n+1) [s]).
    """
    u = np.linspace(0.0, 1.0, n + 1)
    length = windows[:, 1] - windows[:, 0]
    t = windows[:, :1] + length[:, None] * u[None, :]
    w = np.broadcast_to((length / n)[:, None], t.shape).copy()
    w[:, 0] *= 0.5
    w[:, -1] *= 0.5
    return t, w


def _refine_extremum(f, windows, i_best, v_best, group, n_groups: int, sign: float, n=64):
    """Per group, the extremum (sign +1: max, -1: min) of f over its windows' sample grids.

    windows (K, 2) [s] with n + 1 samples each (:func:`_window_samples`); i_best, v_best
    (K,) the best sample of each window and sign times its value; group (K,) the group of
    each window; f(t (G,), groups (G,)) -> (G,). The best sample of each group is refined
    by one vectorised golden-section search between its neighbours (to 1 ms). Returns
    (n_groups,), nan for a group without windows.
    """
    out = np.full(n_groups, np.nan)
    if not len(windows):
        return out
    order = np.lexsort((-v_best, group))  # by group, best window first
    first = order[np.concatenate([[True], np.diff(group[order]) != 0])]
    k, i, g = first, i_best[first], group[first]
    u = np.linspace(0.0, 1.0, n + 1)
    start, length = windows[k, 0], windows[k, 1] - windows[k, 0]
    a = start + length * u[np.maximum(i - 1, 0)]  # the sample times, as _window_samples
    b = start + length * u[np.minimum(i + 1, n)]
    _, best = _golden_max(lambda x: sign * f(x, g), a, b, 1e-3)
    out[g] = np.maximum(v_best[k], best) * sign
    return out


STATS_BLOCK_WINDOWS = 256
"""Windows sampled at once by :func:`window_stats_many` (temporaries that stay in cache)."""


def _sample_windows(pos, windows, r_site_m, body):
    """Per window (K, 2) [s] of a site at r_site_m (K, 3) [m]: the trapezoid integrals of
    range, altitude and radius over the 65 samples [m s], the sampled altitude extremes
    [m] and each window's nearest and farthest sample (index and range [m]; the farthest
    as -range), evaluated STATS_BLOCK_WINDOWS windows at a time."""
    k_all = len(windows)
    sums, alt_ext, ranges = np.empty((3, k_all)), np.full((2, k_all), np.nan), np.empty((2, k_all))
    best = np.empty((2, k_all), dtype=np.int64)
    for k in range(0, k_all, STATS_BLOCK_WINDOWS):
        sl = slice(k, k + STATS_BLOCK_WINDOWS)
        tt, wt = _window_samples(windows[sl])
        r = np.ascontiguousarray(pos(tt.ravel()).T).reshape(3, *tt.shape)  # (3, Kb, 65)
        d = r - r_site_m[sl].T[:, :, None]
        rng = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])  # as np.linalg.norm
        rad = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
        sums[0, sl], sums[2, sl] = np.sum(rng * wt, axis=1), np.sum(rad * wt, axis=1)
        if body is None:
            sums[1, sl] = np.nan
        else:  # (N, 3) in column order: the same values, faster
            alt = body.altitude_approx_m(r.reshape(3, -1).T).reshape(tt.shape)
            sums[1, sl] = np.sum(alt * wt, axis=1)
            alt_ext[0, sl], alt_ext[1, sl] = np.min(alt, axis=1), np.max(alt, axis=1)
        rows = np.arange(len(tt))
        best[0, sl], best[1, sl] = np.argmax(-rng, axis=1), np.argmax(rng, axis=1)
        ranges[0, sl], ranges[1, sl] = -rng[rows, best[0, sl]], rng[rows, best[1, sl]]
    return sums, alt_ext, best, ranges


def window_stats(
    traj, site: Site, windows: np.ndarray, duration_s: float, body: Ellipsoid | None = None
) -> WindowStats:
    """Statistics of ``windows`` (K, 2) [s] of ``site`` over [t0_s, t0_s + duration_s].

    See :func:`window_stats_many`.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame] and ``t0_s``.
    site : Site
        The site (body frame).
    windows : ndarray (K, 2)
        The site's windows [start_s, end_s] [s].
    duration_s : float
        Length of the span the statistics cover [s].
    body : Ellipsoid, optional
        For the altitudes; nan altitudes when None.

    Returns
    -------
    WindowStats
        The site's statistics.
    """
    return window_stats_many(traj, [site], [windows], duration_s, body)[0]


def window_stats_many(
    traj,
    sites: Sequence[Site],
    windows: Sequence[np.ndarray],
    duration_s: float,
    body: Ellipsoid | None = None,
    chunk_windows: int = 20_000,
) -> list[WindowStats]:
    """Statistics of each site's ``windows`` (K_m, 2) [s] over [t0_s, t0_s + duration_s].

    One :class:`WindowStats` per site, vectorised over sites (one golden-section search
    per extremum for every group of sites holding about ``chunk_windows`` windows; the
    samples are evaluated and reduced STATS_BLOCK_WINDOWS windows at a time, bit for bit
    as all at once; both bound the memory). max_gap_s
    includes the time before the first and after the last window. Range, altitude and
    radius while visible are sampled at 65 points per window and time-weighted by the
    trapezoid rule (the means); the minimum and maximum range are refined by golden
    section around the best sample (to 1 ms), altitude extremes are the sampled ones.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame] and ``t0_s``.
    sites : sequence of Site
        The M sites (body frame).
    windows : sequence of ndarray (K_m, 2)
        One array of windows [start_s, end_s] [s] per site.
    duration_s : float
        Length of the span the statistics cover [s].
    body : Ellipsoid, optional
        For the altitudes; nan altitudes when None.
    chunk_windows : int, default 20_000
        About this many windows are processed at once.

    Returns
    -------
    list of WindowStats
        One per site, in order.

    Raises
    ------
    ValueError
        If ``windows`` does not hold one array per site.
    """
    w_all = [np.asarray(w, dtype=float).reshape(-1, 2) for w in windows]
    if len(w_all) != len(sites):
        raise ValueError(f"windows must hold one array per site: {len(w_all)} != {len(sites)}")
    out, k0, held = [], 0, 0
    for k, w in enumerate(w_all):
        held += len(w)
        if held >= chunk_windows or k == len(w_all) - 1:
            out += _stats_chunk(traj, sites[k0 : k + 1], w_all[k0 : k + 1], duration_s, body)
            k0, held = k + 1, 0
    return out


def _stats_chunk(traj, sites, w_all, duration_s, body) -> list[WindowStats]:
    """:func:`window_stats_many` for one group of sites (windows w_all, one per site)."""
    m = len(sites)
    counts = np.array([len(w) for w in w_all], dtype=np.int64)
    w = np.concatenate(w_all) if m else np.empty((0, 2))
    group = np.repeat(np.arange(m), counts)
    r_sites = site_arrays(sites)[0]
    t0, nan = float(traj.t0_s), float("nan")
    none = WindowStats(0.0, 0, nan, nan, float(duration_s), *[nan] * 7)
    if not len(w):
        return [none] * m
    lengths = w[:, 1] - w[:, 0]
    total = np.bincount(group, lengths, minlength=m)
    pos = position_evaluator(traj)
    sums, alt_ext, best, ranges = _sample_windows(pos, w, r_sites[group], body)

    def range_at(x, g):
        return np.linalg.norm(pos(x) - r_sites[g], axis=1)

    r_min = _refine_extremum(range_at, w, best[0], ranges[0], group, m, -1.0)
    r_max = _refine_extremum(range_at, w, best[1], ranges[1], group, m, +1.0)
    s_rng, s_alt, s_rad = (np.bincount(group, x, minlength=m) for x in sums)  # per site
    ends = np.cumsum(counts)
    out = []
    for k in range(m):
        if counts[k] == 0:
            out.append(none)
            continue
        sl = slice(ends[k] - counts[k], ends[k])
        edges = np.concatenate([[t0], w[sl].ravel(), [t0 + duration_s]])
        out.append(
            WindowStats(
                visible_fraction=float(total[k]) / float(duration_s),
                n_windows=int(counts[k]),
                mean_window_s=float(np.mean(lengths[sl])),
                max_window_s=float(np.max(lengths[sl])),
                max_gap_s=float(np.max(edges[1::2] - edges[0::2])),  # [t0, s0], ..., [e, end]
                mean_range_visible_m=float(s_rng[k] / total[k]),
                min_range_visible_m=float(r_min[k]),
                max_range_visible_m=float(r_max[k]),
                mean_altitude_visible_m=float(s_alt[k] / total[k]),
                min_altitude_visible_m=float(np.min(alt_ext[0, sl])),
                max_altitude_visible_m=float(np.max(alt_ext[1, sl])),
                mean_radius_visible_m=float(s_rad[k] / total[k]),
            )
        )
    return out


__all__ = ["WindowStats", "window_stats", "window_stats_many"]
