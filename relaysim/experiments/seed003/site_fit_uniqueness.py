"""Is seed 003's site fit unique? Mirror images of a layout and the spread of the answers.

A layout's :func:`symmetry_images` (the mirror images that keep seed 003's rule, see
:mod:`relaysim.experiments.seed003.site_fit`) fit a target exactly as well as the layout
itself; :func:`uniqueness` counts those as one answer and measures how far the other
optimiser answers of :func:`~relaysim.experiments.seed003.site_fit.fit_layout` are from
the best one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .site_fit import LayoutFit, rms_residual
from .site_fit_map import VisibilityMap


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
    kept = np.empty((0, 6))
    for x in layouts:  # against all kept at once: the same maxima as pair by pair
        d_lat = np.max(np.abs(x[:3] - kept[:, :3]), axis=1, initial=-np.inf)
        d_lon = np.max(_angle_gap_deg(x[3:], kept[:, 3:]), axis=1, initial=-np.inf)
        if np.all(np.maximum(d_lat, d_lon) > same_deg):
            kept = np.vstack([kept, x])
    return list(kept)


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


__all__ = [
    "Uniqueness",
    "symmetry_images",
    "uniqueness",
]
