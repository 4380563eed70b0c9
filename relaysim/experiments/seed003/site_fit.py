"""Fit seed 003's probe sites to its Table 2 (an inverse problem of six parameters).

Seed 003 places six probes by a rule (:func:`relaysim.physics.surface.paper_layout`):
three latitudes lat_0..2 and three angles theta_0..2; probe k (k = 0, 1, 2) sits at
(lat_k, theta_k) and probe k+3 at (lat_{(k+1) mod 3}, theta_k + pi). The paper prints the
visible fraction of each probe (Table 2) but not the sites. Given one orbiter
trajectory, this module finds the six parameters whose visible fractions match a target
best (least RMS residual):

1. :func:`~relaysim.experiments.seed003.site_fit_map.visibility_map`: the visible
   fraction on a latitude x longitude grid from uniformly time-sampled elevations
   (samples x sites, chunked; one matrix product per chunk), interpolated by a bicubic
   spline periodic in longitude (:mod:`relaysim.experiments.seed003.site_fit_map`);
2. :func:`fit_layout`: ``scipy.optimize.differential_evolution`` on the map, from
   several seeds (the spread of their answers says whether the fit is unique:
   :mod:`relaysim.experiments.seed003.site_fit_uniqueness`);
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
from scipy.optimize import differential_evolution, minimize

from ...physics.body import Ellipsoid
from ...physics.surface import site_from_latlon
from ...physics.windows import find_windows_many
from .site_fit_map import LAT_BOUNDS_DEG, VisibilityMap

THETA_BOUNDS_DEG = (0.0, 360.0)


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


def _rms(v) -> float:
    return float(np.sqrt(np.mean(np.square(v))))


__all__ = [
    "LayoutFit",
    "exact_fractions",
    "fit_layout",
    "layout_latlon_deg",
    "refine_exact",
    "rms_residual",
]
