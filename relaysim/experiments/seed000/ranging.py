"""Seed 000's ranging experiments (Nelson, Creusere, Butcher), reproduced.

Choices the paper leaves open, made here:
- Orbiter-fix and probe-fix passes: one pass of seed 003's Eros orbit over four probes,
  a triangle and its centre (the 3-probe cases drop the centre one); see
  :mod:`relaysim.experiments.seed000.passes`.
- "variance of 0.1 m" is read as sigma^2 = 0.1 m^2 (sigma = 0.316 m).
- Ranges are the two-way light-time ranges (zero delay, midpoint tag) plus noise; each fix
  is compared with the orbiter's position at the midpoint tag.
- Delay analysis (:mod:`relaysim.experiments.seed000.delay`): seed 003's Vesta (2) and
  Gaspra scenarios, distance = the orbiter-probe range while visible.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from relaysim.estimation.bounds import range_crlb
from relaysim.estimation.trilateration import (
    gauss_newton_batch,
    lls_batch,
)
from relaysim.physics.lighttime import two_way_light_time

from .delay import PAPER_TABLE1, PAPER_TABLE2, delay_experiment
from .passes import PassGeometry, pass_geometry

PAPER_SIGMA_M = math.sqrt(0.1)


def _rms(err: np.ndarray, axis=0) -> np.ndarray:
    return np.sqrt(np.mean(err**2, axis=axis))


def _track(geom, idx, method, iterations, sigma_m, n_runs, rng, tol_m=1e-6):
    """Fix the orbiter along the pass from probes ``idx``; (N,) RMS errors, ok fractions."""
    p = geom.probes_m[idx]
    outward = p.mean(axis=0) / np.linalg.norm(p.mean(axis=0))
    noise = rng.normal(0.0, sigma_m, (geom.t_s.size, n_runs, len(idx)))
    rms = np.empty(geom.t_s.size)
    ok = np.empty(geom.t_s.size)
    prev = None
    anchors = np.broadcast_to(p, (n_runs, len(idx), 3))
    for k in range(geom.t_s.size):
        r = geom.ranges_m[k, idx][None, :] + noise[k]
        if method == "lls":
            res = lls_batch(anchors, r, prior_normal=outward)
        else:
            res = gauss_newton_batch(
                anchors, r, x0_m=prev, prior_normal=outward, iterations=iterations, tol_m=tol_m
            )
            keep = res.position_m if prev is None else prev
            prev = np.where(res.ok[:, None], res.position_m, keep)
        err = np.linalg.norm(res.position_m - geom.orbiter_m[k], axis=-1)
        rms[k] = _rms(err)
        ok[k] = np.mean(res.ok)
    return rms, ok


def orbiter_pass_experiment(
    n_runs: int = 100,
    range_sigma_m: float = PAPER_SIGMA_M,
    iterations: tuple[int, ...] = (3, 5, 10),
    seed: int = 0,
    geometry: PassGeometry | None = None,
) -> pd.DataFrame:
    """Seed 000 Figs 2-4: orbiter fix error along one pass, one row per epoch x case.

    Cases: LLS with 4 probes (no iterations) and Gauss-Newton with 3 and 4 probes at each
    of ``iterations``, previous fix as initial guess.

    Parameters
    ----------
    n_runs : int, default 100
        Monte Carlo runs per epoch (RMS over them).
    range_sigma_m : float, default sqrt(0.1)
        Range noise sigma [m] (the paper's "variance of 0.1 m").
    iterations : tuple of int, default (3, 5, 10)
        Gauss-Newton iteration counts.
    seed : int, default 0
        Seed of the noise.
    geometry : PassGeometry, optional
        The pass (default :func:`pass_geometry` with its defaults).

    Returns
    -------
    pandas.DataFrame
        Columns: scenario, sample, t_s [s], elevation_min_deg, method, n_probes,
        iterations, sigma_m, rms_error_m, rms_crlb_m [m], pdop, ok_fraction.
    """
    g = geometry or pass_geometry()
    rng = np.random.default_rng(seed)
    cases = [("lls", 4, 0)] + [("gauss-newton", n, it) for it in iterations for n in (3, 4)]
    rows = []
    for method, n_probes, it in cases:
        idx = [0, 1, 2, 3][:n_probes]
        rms, ok = _track(g, idx, method, it, range_sigma_m, n_runs, rng)
        b = range_crlb(
            g.orbiter_m, np.broadcast_to(g.probes_m[idx], (g.t_s.size, n_probes, 3)), range_sigma_m
        )
        for k in range(g.t_s.size):
            rows.append(
                {
                    "scenario": f"orbiter-pass eros {method} {n_probes} probes"
                    + (f" {it} it" if it else ""),
                    "sample": k,
                    "t_s": g.t_s[k],
                    "elevation_min_deg": g.elevation_min_deg[k],
                    "method": method,
                    "n_probes": n_probes,
                    "iterations": it,
                    "sigma_m": range_sigma_m,
                    "rms_error_m": rms[k],
                    "rms_crlb_m": b.crlb_m[k],
                    "pdop": b.pdop[k],
                    "ok_fraction": ok[k],
                }
            )
    return pd.DataFrame(rows)


def noise_level_experiment(
    n_runs: int = 100,
    variances_m2: tuple[float, ...] = (0.01, 0.1, 1.0, 10.0),
    seed: int = 0,
    geometry: PassGeometry | None = None,
) -> pd.DataFrame:
    """Seed 000 Fig 5: Gauss-Newton, 4 probes, to convergence, at several noise levels.

    Parameters
    ----------
    n_runs : int, default 100
        Monte Carlo runs per epoch.
    variances_m2 : tuple of float, default (0.01, 0.1, 1.0, 10.0)
        Range noise variances sigma^2 [m^2].
    seed : int, default 0
        Seed of the noise.
    geometry : PassGeometry, optional
        The pass (default :func:`pass_geometry` with its defaults).

    Returns
    -------
    pandas.DataFrame
        One row per variance x epoch; columns: scenario, sample, t_s [s],
        elevation_min_deg, method, n_probes, iterations ("converged"), sigma_m,
        variance_m2, rms_error_m, rms_crlb_m [m], ok_fraction.
    """
    g = geometry or pass_geometry()
    rng = np.random.default_rng(seed)
    rows = []
    for var in variances_m2:
        sig = math.sqrt(var)
        rms, ok = _track(g, [0, 1, 2, 3], "gauss-newton", None, sig, n_runs, rng)
        b = range_crlb(g.orbiter_m, np.broadcast_to(g.probes_m, (g.t_s.size, 4, 3)), sig)
        for k in range(g.t_s.size):
            rows.append(
                {
                    "scenario": f"orbiter-pass eros noise {var:g} m2",
                    "sample": k,
                    "t_s": g.t_s[k],
                    "elevation_min_deg": g.elevation_min_deg[k],
                    "method": "gauss-newton",
                    "n_probes": 4,
                    "iterations": "converged",
                    "sigma_m": sig,
                    "variance_m2": var,
                    "rms_error_m": rms[k],
                    "rms_crlb_m": b.crlb_m[k],
                    "ok_fraction": ok[k],
                }
            )
    return pd.DataFrame(rows)


def probe_pass_experiment(
    n_runs: int = 100,
    n_samples: int = 51,
    rates: tuple[int, ...] = (1, 2, 3, 4),
    range_sigma_m: float = PAPER_SIGMA_M,
    seed: int = 0,
    geometry: PassGeometry | None = None,
) -> pd.DataFrame:
    """Seed 000 Figs 6-7: fix of the centre probe from ranges along the pass, known orbit.

    ``n_samples`` epochs evenly over the pass. For each rate 1/k and each n (the first n
    full-rate samples, the time along the pass), every k-th of them is used; Gauss-Newton
    to convergence from the probe's nominal site.

    Parameters
    ----------
    n_runs : int, default 100
        Monte Carlo runs per case.
    n_samples : int, default 51
        Full-rate range epochs over the pass.
    rates : tuple of int, default (1, 2, 3, 4)
        The k of each rate 1/k.
    range_sigma_m : float, default sqrt(0.1)
        Range noise sigma [m].
    seed : int, default 0
        Seed of the noise.
    geometry : PassGeometry, optional
        The pass (default :func:`pass_geometry` with its defaults); the centre probe is
        fixed.

    Returns
    -------
    pandas.DataFrame
        One row per rate x n with at least 3 ranges used; columns: scenario, rate,
        n_samples, n_used, sigma_m, rms_error_m (of the ok fixes; inf if none),
        rms_crlb_m [m], ok_fraction.
    """
    g0 = geometry or pass_geometry()
    t = np.linspace(g0.t_s[0], g0.t_s[-1], n_samples)
    probe = g0.probes_m[3]
    lt = two_way_light_time(g0.traj, probe, t)
    anchors_all = lt.r_orbiter_tag_b_m
    rng = np.random.default_rng(seed)
    noise = rng.normal(0.0, range_sigma_m, (n_runs, n_samples))
    rows = []
    for k in rates:
        for n in range(3, n_samples + 1):
            sel = np.arange(0, n, k)
            if sel.size < 3:
                continue
            a = np.broadcast_to(anchors_all[sel], (n_runs, sel.size, 3))
            r = lt.two_way_range_m[sel][None, :] + noise[:, sel]
            res = gauss_newton_batch(a, r, x0_m=probe, max_iterations=30, tol_m=1e-6)
            err = np.linalg.norm(res.position_m - probe, axis=-1)
            okm = res.ok
            b = range_crlb(probe, anchors_all[sel], range_sigma_m)
            rows.append(
                {
                    "scenario": f"probe-pass eros rate 1/{k}",
                    "rate": f"1/{k}",
                    "n_samples": n,
                    "n_used": sel.size,
                    "sigma_m": range_sigma_m,
                    "rms_error_m": float(_rms(err[okm])) if okm.any() else np.inf,
                    "rms_crlb_m": float(b.crlb_m),
                    "ok_fraction": float(okm.mean()),
                }
            )
    return pd.DataFrame(rows)


def pass_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per case of a pass experiment: RMS over the pass of the RMS error and of the CRLB,
    and the same over the middle half of the pass (away from the low-elevation ends).

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`orbiter_pass_experiment` or :func:`noise_level_experiment`.

    Returns
    -------
    pandas.DataFrame
        One row per (scenario, method, n_probes, iterations, sigma_m): rms_error_m,
        rms_crlb_m, mid_rms_error_m, mid_rms_crlb_m, max_error_m [m], ok_fraction (mean).
    """

    def agg(g):
        n = g["sample"].max() + 1
        mid = g[(g["sample"] >= n // 4) & (g["sample"] < n - n // 4)]
        return pd.Series(
            {
                "rms_error_m": _rms(g["rms_error_m"].to_numpy()),
                "rms_crlb_m": _rms(g["rms_crlb_m"].to_numpy()),
                "mid_rms_error_m": _rms(mid["rms_error_m"].to_numpy()),
                "mid_rms_crlb_m": _rms(mid["rms_crlb_m"].to_numpy()),
                "max_error_m": g["rms_error_m"].max(),
                "ok_fraction": g["ok_fraction"].mean(),
            }
        )

    keys = ["scenario", "method", "n_probes", "iterations", "sigma_m"]
    return df.groupby(keys, sort=False)[list(df.columns)].apply(agg).reset_index()


def run_ranging_experiments(
    seed: int = 0, n_runs: int = 100, delay: bool = True, scenarios_dir: str | None = None
) -> dict[str, pd.DataFrame]:
    """All of seed 000's experiments: name -> DataFrame (for ``relaysim reproduce``).

    Parameters
    ----------
    seed : int, default 0
        Seed of the orbiter pass; the noise-level and probe-pass experiments use seed + 1
        and seed + 2.
    n_runs : int, default 100
        Monte Carlo runs of each experiment.
    delay : bool, default True
        False leaves out the delay analysis ("delay"): ``relaysim reproduce`` runs it
        after the seed 003 scenarios, on their orbit statistics.
    scenarios_dir : str, optional
        Where the bundled scenarios are (default
        :func:`~relaysim.experiments.bundled.default_scenarios_dir`).

    Returns
    -------
    dict of str to pandas.DataFrame
        "orbiter_pass", "orbiter_pass_summary", "noise_levels", "noise_levels_summary",
        "probe_pass" and, with ``delay``, "delay".
    """
    g = pass_geometry(scenarios_dir=scenarios_dir)
    orb = orbiter_pass_experiment(n_runs=n_runs, seed=seed, geometry=g)
    noise = noise_level_experiment(n_runs=n_runs, seed=seed + 1, geometry=g)
    out = {
        "orbiter_pass": orb,
        "orbiter_pass_summary": pass_summary(orb),
        "noise_levels": noise,
        "noise_levels_summary": pass_summary(noise),
        "probe_pass": probe_pass_experiment(n_runs=n_runs, seed=seed + 2, geometry=g),
    }
    if delay:
        out["delay"] = delay_experiment(scenarios_dir=scenarios_dir)
    return out


__all__ = [
    "orbiter_pass_experiment",
    "noise_level_experiment",
    "probe_pass_experiment",
    "delay_experiment",
    "PAPER_TABLE1",
    "PAPER_TABLE2",
    "pass_summary",
    "run_ranging_experiments",
]
