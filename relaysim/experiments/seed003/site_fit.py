"""Fit seed 003's probe sites to its Table 2 (an inverse problem of six parameters).

Seed 003 places six probes by a rule (:func:`relaysim.physics.surface.paper_layout`):
three latitudes lat_0..2 and three angles theta_0..2; probe k (k = 0, 1, 2) sits at
(lat_k, theta_k) and probe k+3 at (lat_{(k+1) mod 3}, theta_k + pi). The paper prints the
visible fraction of each probe (Table 2) but not the sites. Given one orbiter
trajectory, this module finds the six parameters whose visible fractions match a target
best (least RMS residual):

1. :func:`visibility_map`: the visible fraction on a latitude x longitude grid from
   uniformly time-sampled elevations (samples x sites, chunked; one matrix product per
   chunk), interpolated by a bicubic spline periodic in longitude;
2. :func:`fit_layout`: ``scipy.optimize.differential_evolution`` on the map, from
   several seeds (the spread of their answers says whether the fit is unique);
3. :func:`refine_exact`: the best answer re-evaluated with root-found windows
   (:func:`~relaysim.physics.windows.find_windows_many`), the map's local error added
   back as an offset and the fit polished again, ``iterations`` times.

Parameters are a vector (6,) [lat_0, lat_1, lat_2, theta_0, theta_1, theta_2] in
degrees. Angles are degrees only at this module's interface (the fitted sites are
written into a scenario's ``lat_deg``/``lon_deg`` keys); computations are in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import RectBivariateSpline
from scipy.optimize import differential_evolution, minimize

from ...physics.body import Ellipsoid
from ...physics.surface import site_from_latlon
from ...physics.windows import find_windows_many

LAT_BOUNDS_DEG = (-90.0, 90.0)
THETA_BOUNDS_DEG = (0.0, 360.0)
PAD = 3
"""Longitude columns copied on each side of the grid so the spline is periodic."""


def layout_latlon_deg(params_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sites of seed 003's rule from parameters (see the module docstring).

    Parameters
    ----------
    params_deg : numpy.ndarray
        (..., 6) [lat_0, lat_1, lat_2, theta_0, theta_1, theta_2] [deg].

    Returns
    -------
    lat_deg : numpy.ndarray
        (..., 6) latitudes [deg], probe k in column k (p1 .. p6); the same pairing as
        :func:`~relaysim.physics.surface.paper_layout`.
    lon_deg : numpy.ndarray
        (..., 6) longitudes [deg] in [0, 360), likewise.
    """
    x = np.asarray(params_deg, dtype=float)
    lat, theta = x[..., :3], x[..., 3:6]
    lats = np.concatenate([lat, np.roll(lat, -1, axis=-1)], axis=-1)
    lons = np.concatenate([theta, theta + 180.0], axis=-1) % 360.0
    return lats, lons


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


def rms_residual(params_deg: np.ndarray, vmap: VisibilityMap, target: np.ndarray, offset=0.0):
    """RMS over the six probes of map + offset - target (the fits' objective).

    Parameters
    ----------
    params_deg : numpy.ndarray
        (6,) or (6, S) layout parameters [deg] (S: a vectorised population).
    vmap : VisibilityMap
        The map.
    target : numpy.ndarray
        (6,) target visible fractions, probe k in column k.
    offset : float or numpy.ndarray, default 0.0
        Added to the map's fractions ((6,): one per probe).

    Returns
    -------
    numpy.ndarray
        () or (S,) RMS residual.
    """
    x = np.asarray(params_deg, dtype=float)
    lat, lon = layout_latlon_deg(np.moveaxis(x, 0, -1))
    res = vmap(lat, lon) + offset - np.asarray(target, dtype=float)
    return np.sqrt(np.mean(res**2, axis=-1))


@dataclass(frozen=True)
class LayoutFit:
    """One optimiser answer.

    Parameters
    ----------
    params_deg : numpy.ndarray
        (6,) layout parameters [deg], thetas in [0, 360).
    rms : float
        Its RMS residual on the map.
    seed : int
        The optimiser's seed.
    status : str
        "ok" or "not converged".
    message : str
        The optimiser's message.
    """

    params_deg: np.ndarray
    rms: float
    seed: int
    status: str
    message: str


def _canonical(x: np.ndarray) -> np.ndarray:
    y = np.array(x, dtype=float)
    y[3:] %= 360.0
    return y


def fit_layout(
    vmap: VisibilityMap,
    target: np.ndarray,
    seeds=range(8),
    maxiter: int = 300,
    popsize: int = 20,
    bounds=None,
) -> list[LayoutFit]:
    """Differential evolution (vectorised over the population, L-BFGS-B polish) of the
    six parameters against ``target`` on ``vmap``, once per seed.

    Parameters
    ----------
    vmap : VisibilityMap
        The map.
    target : numpy.ndarray
        (6,) target visible fractions.
    seeds : iterable of int, default range(8)
        One optimisation per seed.
    maxiter : int, default 300
        Generations of differential evolution.
    popsize : int, default 20
        Population size multiplier (scipy's ``popsize``).
    bounds : sequence of (float, float), optional
        Six (low, high) pairs [deg]; default latitudes in [-90, 90] and thetas in
        [0, 360] (narrow a pair to a known value to fit fewer parameters).

    Returns
    -------
    list of LayoutFit
        One per seed, best (lowest RMS) first.
    """
    if bounds is None:
        bounds = [LAT_BOUNDS_DEG] * 3 + [THETA_BOUNDS_DEG] * 3
    out = []
    for seed in seeds:
        r = differential_evolution(
            rms_residual,
            bounds,
            args=(vmap, target),
            seed=int(seed),
            maxiter=maxiter,
            popsize=popsize,
            tol=1e-8,
            vectorized=True,
            updating="deferred",
            polish=True,
        )
        x = _canonical(r.x)
        status = "ok" if r.success else "not converged"
        out.append(LayoutFit(x, float(rms_residual(x, vmap, target)), int(seed), status, r.message))
    return sorted(out, key=lambda f: f.rms)


def exact_fractions(traj, body: Ellipsoid, params_deg, mask_rad: float = 0.0) -> np.ndarray:
    """Visible fractions of the layout ``params_deg`` from root-found windows
    (:func:`~relaysim.physics.windows.find_windows_many`).

    Parameters
    ----------
    traj : Trajectory
        The orbiter's trajectory.
    body : Ellipsoid
        The body.
    params_deg : numpy.ndarray
        (6,) layout parameters [deg].
    mask_rad : float, default 0.0
        Elevation mask [rad].

    Returns
    -------
    numpy.ndarray
        (6,) the summed window lengths over the trajectory's duration, as
        ``window_stats_many`` computes ``visible_fraction``.
    """
    lat, lon = layout_latlon_deg(params_deg)
    sites = [
        site_from_latlon(body, f"p{k + 1}", math.radians(a), math.radians(o))
        for k, (a, o) in enumerate(zip(lat, lon, strict=True))
    ]
    windows = find_windows_many(traj, sites, mask_rad)
    return np.array([float(np.sum(w[:, 1] - w[:, 0])) / traj.duration_s for w in windows])


def refine_exact(
    traj,
    body: Ellipsoid,
    vmap: VisibilityMap,
    params_deg: np.ndarray,
    target: np.ndarray,
    mask_rad: float = 0.0,
    iterations: int = 1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polish ``params_deg`` against exact windows: the map's error at the current sites
    (exact - map, (6,)) is added to the map as an offset and the RMS re-minimised
    (Nelder-Mead) ``iterations`` times; the exactly best of the iterates is kept.

    Parameters
    ----------
    traj : Trajectory
        The orbiter's trajectory.
    body : Ellipsoid
        The body.
    vmap : VisibilityMap
        The map.
    params_deg : numpy.ndarray
        (6,) starting parameters [deg] (the best map fit).
    target : numpy.ndarray
        (6,) target visible fractions.
    mask_rad : float, default 0.0
        Elevation mask [rad].
    iterations : int, default 1
        Offset-and-polish rounds.

    Returns
    -------
    params_deg : numpy.ndarray
        (6,) the best parameters [deg].
    exact : numpy.ndarray
        (6,) their exact visible fractions.
    map_error : numpy.ndarray
        (6,) exact - map at the returned sites.
    """
    x = _canonical(params_deg)
    f = exact_fractions(traj, body, x, mask_rad)
    best = (x, f)
    for _ in range(iterations):
        lat, lon = layout_latlon_deg(x)
        offset = f - vmap(lat, lon)
        r = minimize(
            rms_residual,
            x,
            args=(vmap, target, offset),
            method="Nelder-Mead",
            options={"xatol": 1e-3, "fatol": 1e-7, "maxiter": 2000},
        )
        x = _canonical(r.x)
        x[:3] = np.clip(x[:3], *LAT_BOUNDS_DEG)
        f = exact_fractions(traj, body, x, mask_rad)
        if _rms(f - target) < _rms(best[1] - target):
            best = (x, f)
    lat, lon = layout_latlon_deg(best[0])
    return best[0], best[1], best[1] - vmap(lat, lon)


def symmetry_images(params_deg: np.ndarray) -> np.ndarray:
    """The 512 layouts related to ``params_deg`` by mirror images that keep the rule.

    Each latitude negated or not, each theta_k mapped to theta_k, theta_k + 180, -theta_k
    or 180 - theta_k (a pair stays a pair 180 deg apart).

    Parameters
    ----------
    params_deg : numpy.ndarray
        (6,) layout parameters [deg].

    Returns
    -------
    numpy.ndarray
        (512, 6) [deg], thetas in [0, 360); ``params_deg`` itself among them.
    """
    x = np.asarray(params_deg, dtype=float)
    signs = np.array(np.meshgrid(*[[1.0, -1.0]] * 3, indexing="ij")).reshape(3, -1).T
    ops = np.array(np.meshgrid(*[range(4)] * 3, indexing="ij")).reshape(3, -1).T
    th = x[3:]
    choices = np.stack([th, th + 180.0, -th, 180.0 - th])  # (4, 3)
    thetas = choices[ops, np.arange(3)] % 360.0  # (64, 3)
    lats = signs * x[:3]  # (8, 3)
    lat_rep = np.repeat(lats, len(thetas), axis=0)
    return np.column_stack([lat_rep, np.tile(thetas, (len(lats), 1))])


def _angle_gap_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


def _distinct(layouts: np.ndarray, same_deg: float) -> list[np.ndarray]:
    """Layouts (K, 6) [deg] with near-duplicates (every parameter within same_deg) dropped."""
    kept: list[np.ndarray] = []
    for x in layouts:
        if all(
            max(np.max(np.abs(x[:3] - y[:3])), np.max(_angle_gap_deg(x[3:], y[3:]))) > same_deg
            for y in kept
        ):
            kept.append(x)
    return kept


@dataclass(frozen=True)
class Uniqueness:
    """Is the best fit unique?

    Parameters
    ----------
    tol : float
        The RMS margin defining "as good as the best".
    n_images : int
        Distinct symmetry images (:func:`symmetry_images`) of the best within it.
    n_near : int
        Optimiser answers (seeds) within it.
    lat_spread_deg, lon_spread_deg : float
        The largest parameter distance of those answers from the best [deg], each first
        mapped to its nearest symmetry image.
    shift_range_deg : float
        The width of the interval of global theta shifts (all three at once) that stay
        within ``tol`` [deg].
    statement : str
        The conclusion in words.
    """

    tol: float
    n_images: int
    n_near: int
    lat_spread_deg: float
    lon_spread_deg: float
    shift_range_deg: float
    statement: str


def uniqueness(
    vmap: VisibilityMap,
    target: np.ndarray,
    fits: list[LayoutFit],
    tol: float = 1e-3,
    same_deg: float = 1.0,
) -> Uniqueness:
    """Uniqueness of ``fits[0]`` (the best) against the other answers and its images.

    Parameters
    ----------
    vmap : VisibilityMap
        The map the fits were made on.
    target : numpy.ndarray
        (6,) target visible fractions.
    fits : list of LayoutFit
        From :func:`fit_layout`, best first.
    tol : float, default 1e-3
        RMS margin above the best that counts as as good.
    same_deg : float, default 1.0
        Answers closer than this to an image (each parameter) [deg] are the same solution.

    Returns
    -------
    Uniqueness
        The counts, spreads and statement.
    """
    best = fits[0]
    images = symmetry_images(best.params_deg)
    img_rms = rms_residual(images.T, vmap, target)
    n_images = len(_distinct(images[img_rms <= best.rms + tol], same_deg))
    near = [f for f in fits if f.rms <= best.rms + tol]
    lat_gap = lon_gap = 0.0
    for f in near:
        im = symmetry_images(f.params_deg)
        d_lat = np.max(np.abs(im[:, :3] - best.params_deg[:3]), axis=1)
        d_lon = np.max(_angle_gap_deg(im[:, 3:], best.params_deg[3:]), axis=1)
        k = int(np.argmin(np.maximum(d_lat, d_lon)))
        lat_gap, lon_gap = max(lat_gap, d_lat[k]), max(lon_gap, d_lon[k])
    shifts = np.arange(-180.0, 180.0, 0.5)
    shifted = np.repeat(best.params_deg[None, :], len(shifts), axis=0)
    shifted[:, 3:] += shifts[:, None]
    ok = rms_residual(shifted.T, vmap, target) <= best.rms + tol
    i0 = int(np.argmin(np.abs(shifts)))
    lo, hi = i0, i0
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(shifts) - 1 and ok[hi + 1]:
        hi += 1
    shift_range = float(shifts[hi] - shifts[lo]) + 0.5
    unique = max(lat_gap, lon_gap) <= same_deg
    what = (
        f"unique modulo {n_images} mirror image(s) within RMS +{tol:g}"
        if unique
        else f"not unique: {len(near)} of {len(fits)} optimiser answers within RMS "
        f"+{tol:g} differ by up to {lat_gap:.1f} deg in latitude and {lon_gap:.1f} deg "
        f"in longitude (modulo {n_images} mirror image(s))"
    )
    return Uniqueness(tol, n_images, len(near), float(lat_gap), float(lon_gap), shift_range, what)


def _rms(v) -> float:
    return float(np.sqrt(np.mean(np.square(v))))


__all__ = [
    "LayoutFit",
    "VisibilityMap",
    "exact_fractions",
    "fit_layout",
    "layout_latlon_deg",
    "refine_exact",
    "rms_residual",
    "sampled_fraction",
    "surface_points",
    "symmetry_images",
    "uniqueness",
    "Uniqueness",
    "visibility_map",
]
