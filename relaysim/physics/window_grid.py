"""Sampling the visibility function g(t) = elevation(t) - mask of contact windows.

The grid the root finder of :mod:`relaysim.physics.windows` brackets the edges on (its
step follows the trajectory's angular rates), the vectorised evaluation of the sign of
g on that grid or at given (time, site) pairs, and the brute-force windows from a
uniform grid: the baseline the root finder is checked and benchmarked against.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from .surface import Site, site_arrays


def position_evaluator(traj) -> Callable[[np.ndarray], np.ndarray]:
    """A function t_s (N,) -> body-frame positions (N, 3) [m], equal to traj.position.

    (:class:`~relaysim.physics.trajectory.Trajectory` evaluates its dense output
    vectorised; this adapter also accepts stubs with only ``position``.)

    Parameters
    ----------
    traj : Trajectory or duck-typed
        Anything with ``position(t_s)`` [m, body frame].

    Returns
    -------
    callable
        t_s (N,) [s] -> positions (N, 3) [m], body frame.
    """
    return lambda t: np.asarray(traj.position(np.asarray(t, dtype=float))).reshape(-1, 3)


def _node_rates_rad_s(traj) -> np.ndarray | None:
    """Fastest rate [rad/s] at each integrator node (N,): the spin rate, the orbiter's
    body-frame speed over its radius |v|/r (angular plus radial motion relative to the
    surface), and its inertial angular rate about the centre."""
    y = getattr(traj, "y_nodes", None)
    if y is None or len(y) < 2:
        return None
    r, v = y[:, :3], y[:, 3:]
    w = np.array([0.0, 0.0, float(traj.omega_rad_s)])
    r2 = np.sum(r * r, axis=1)
    rates = [np.full(len(y), abs(float(traj.omega_rad_s)))]
    rates.append(np.linalg.norm(v, axis=1) / np.sqrt(r2))
    rates.append(np.linalg.norm(np.cross(r, v + np.cross(w, r)), axis=1) / r2)
    return np.max(rates, axis=0)


def default_step_s(traj, fraction: float = 1.0 / 200.0) -> float:
    """Shortest bracketing step [s] over the trajectory.

    ``fraction`` of the shortest of the spin period and the local orbital periods
    2 pi / rate (rates of :func:`_node_rates_rad_s`) at the trajectory's integrator nodes
    ``y_nodes`` (N, 6), when it has them.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame], ``t0_s``, ``t_end_s``,
        ``omega_rad_s``; ``y_nodes`` (N, 6) and ``t_nodes_s`` (N,) are used when present.
    fraction : float, default 1/200
        Fraction of the shortest period.

    Returns
    -------
    float
        The step [s]; (t_end_s - t0_s) / 200 when no rate is > 0 (a non-spinning body
        without nodes).
    """
    rates = _node_rates_rad_s(traj)
    rate = abs(float(traj.omega_rad_s)) if rates is None else float(np.max(rates))
    if not rate > 0.0:
        return float(traj.t_end_s - traj.t0_s) / 200.0
    return fraction * 2.0 * math.pi / rate


def bracket_grid_s(traj, step_s: float | None = None, fraction: float = 1.0 / 200.0):
    """Bracketing sample times (N,) [s] from t0_s to t_end_s inclusive.

    With ``step_s``: uniform, spacing <= step_s. Otherwise adaptive: within each
    integrator step [t_k, t_k+1] the spacing is ``fraction`` of 2 pi / (the faster
    angular rate at its two ends, :func:`default_step_s`'s rates), never above
    ``fraction`` of the spin period; without integrator nodes, uniform at the default.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame], ``t0_s``, ``t_end_s``,
        ``omega_rad_s``; ``y_nodes`` (N, 6) and ``t_nodes_s`` (N,) are used when present.
    step_s : float, optional
        Uniform spacing bound [s]; None for the adaptive grid.
    fraction : float, default 1/200
        Fraction of the local period per sample (adaptive grid and default step).

    Returns
    -------
    ndarray (N,)
        Increasing sample times [s], first t0_s, last t_end_s.

    Raises
    ------
    ValueError
        If the uniform step (given or default) is not > 0.
    """
    t0, t1 = float(traj.t0_s), float(traj.t_end_s)
    rates = _node_rates_rad_s(traj) if step_s is None else None
    t_nodes = getattr(traj, "t_nodes_s", None)
    if rates is None or t_nodes is None or len(t_nodes) != len(rates):
        step = default_step_s(traj, fraction) if step_s is None else float(step_s)
        if not step > 0.0:
            raise ValueError(f"step_s must be > 0, got {step_s}")
        return np.linspace(t0, t1, max(int(math.ceil((t1 - t0) / step)), 1) + 1)
    tn = np.asarray(t_nodes, dtype=float)
    seg_rate = np.maximum(rates[:-1], rates[1:])
    seg_step = fraction * 2.0 * math.pi / seg_rate
    k = np.maximum(np.ceil(np.diff(tn) / seg_step).astype(np.int64), 1)
    seg = np.repeat(np.arange(len(k)), k)
    frac = (np.arange(seg.size) - np.repeat(np.cumsum(k) - k, k)) / np.repeat(k, k)
    t = tn[seg] + frac * np.diff(tn)[seg]
    return np.concatenate([t, [tn[-1]]])


def _h_pairs(r_m, r_sites_m, normals, idx, sin_mask):
    """sin(elevation) - sin(mask) for positions r_m (C, 3) against sites idx (C,).

    sin is increasing on [-pi/2, pi/2], so this has the sign, the roots and the
    extrema locations of elevation - mask; it saves the arcsin.
    """
    d = r_m - r_sites_m[idx]
    return np.einsum("ij,ij->i", d, normals[idx]) / np.sqrt(np.einsum("ij,ij->i", d, d)) - sin_mask


def _h_grid(r_m, r_sites_m, normals, sin_mask):
    """sin(elevation) - sin(mask), (M, N), for positions r_m (N, 3) and M sites.

    Component by component along the N positions (each operation a long loop); equal to
    :func:`_h_pairs` to rounding (~1e-16).
    """
    x, y, z = np.ascontiguousarray(np.reshape(r_m, (-1, 3)).T)
    out = np.empty((len(r_sites_m), x.size))
    for o, p, n in zip(out, r_sites_m, normals, strict=True):
        dx, dy, dz = x - p[0], y - p[1], z - p[2]
        np.multiply(dx, n[0], out=o)
        o += dy * n[1]
        o += dz * n[2]
        dx *= dx
        dy *= dy
        dx += dy
        dz *= dz
        dx += dz
        o /= np.sqrt(dx, out=dx)
    out -= sin_mask
    return out


def sample_windows_many(
    traj,
    sites: Sequence[Site],
    mask_rad: float = 0.0,
    step_s: float = 1.0,
    t_stop_s: float | None = None,
    chunk: int = 1_000_000,
) -> list[np.ndarray]:
    """Brute-force windows from a uniform grid t0_s, t0_s + step_s, ... (the baseline).

    A window runs from its first to its last sample with elevation - mask > 0, so each
    edge is late/early by less than step_s. Samples up to t_stop_s (default t_end_s).
    Returns one (K, 2) [start_s, end_s] array per site.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame], ``t0_s``, ``t_end_s``,
        ``omega_rad_s``; ``y_nodes`` (N, 6) and ``t_nodes_s`` (N,) are used when present.
    sites : sequence of Site
        The M sites (body frame).
    mask_rad : float, default 0.0
        Elevation mask [rad].
    step_s : float, default 1.0
        Sampling step [s].
    t_stop_s : float, optional
        Last time sampled [s] (capped at t_end_s); t_end_s when None.
    chunk : int, default 1_000_000
        Sample times evaluated at once.

    Returns
    -------
    list of ndarray (K_m, 2)
        Per site, windows [first, last visible sample] [s].
    """
    pos_fn = position_evaluator(traj)
    r_sites, normals = site_arrays(sites)
    t0 = float(traj.t0_s)
    t1 = float(traj.t_end_s) if t_stop_s is None else min(float(t_stop_s), float(traj.t_end_s))
    n = int(math.floor((t1 - t0) / step_s + 1e-9)) + 1
    vis = np.empty((len(sites), n), dtype=bool)
    for k0 in range(0, n, chunk):
        tt = t0 + step_s * np.arange(k0, min(k0 + chunk, n))
        vis[:, k0 : k0 + tt.size] = _h_grid(pos_fn(tt), r_sites, normals, math.sin(mask_rad)) > 0
    out = []
    for v in vis:
        edges = np.diff(v.astype(np.int8), prepend=0, append=0)
        first = np.nonzero(edges == 1)[0]
        last = np.nonzero(edges == -1)[0] - 1
        out.append(np.column_stack([t0 + step_s * first, t0 + step_s * last]).astype(float))
    return out


def sample_windows(
    traj, site: Site, mask_rad: float = 0.0, step_s: float = 1.0, t_stop_s: float | None = None
) -> np.ndarray:
    """Brute-force windows (K, 2) of one site; see :func:`sample_windows_many`.

    Parameters
    ----------
    traj : Trajectory or duck-typed
        The orbiter: ``position(t_s) -> (N, 3)`` [m, body frame], ``t0_s``, ``t_end_s``,
        ``omega_rad_s``; ``y_nodes`` (N, 6) and ``t_nodes_s`` (N,) are used when present.
    site : Site
        The site (body frame).
    mask_rad : float, default 0.0
        Elevation mask [rad].
    step_s : float, default 1.0
        Sampling step [s].
    t_stop_s : float, optional
        Last time sampled [s] (capped at t_end_s); t_end_s when None.

    Returns
    -------
    ndarray (K, 2)
        Windows [first, last visible sample] [s].
    """
    return sample_windows_many(traj, [site], mask_rad, step_s, t_stop_s)[0]


__all__ = [
    "position_evaluator",
    "default_step_s",
    "bracket_grid_s",
    "sample_windows_many",
    "sample_windows",
]
