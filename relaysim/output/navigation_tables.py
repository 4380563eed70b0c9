"""Tables and the figure of a run's navigation filters (navigation.csv, its summary).

``navigation.csv``: one row per processed range (orbiter, probe, epoch) or scheduled
tracking point (``measurement`` names it, probe empty): the orbiter's
position and velocity errors against the truth with the filter's 1-sigma, NEES and NIS,
whether the gate edited the range, and each estimated parameter's estimate, sigma and
error. ``navigation_summary.csv``: per orbiter and state (or parameter), the final and
RMS errors beside the final filter sigma and the Cramér-Rao bound of the data with the
a priori, and the fraction of epochs within 3 sigma.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

CORE_COLUMNS = ("t_s", "orbiter", "probe", "measurement", "position_error_m",
                "position_sigma_m", "velocity_error_m_s", "velocity_sigma_m_s", "nees", "nis",
                "edited")  # fmt: skip
"""The fixed leading columns of navigation.csv."""

SETTLED_SIGMA_FRACTION = 0.1
"""The filter has settled once its position sigma is below this fraction of the first
update's (:func:`filter_vs_fixes`)."""


def navigation_frame(results: dict) -> pd.DataFrame:
    """navigation.csv: every navigation record of every orbiter, in time order.

    Parameters
    ----------
    results : dict of str to NavigationResult
        Orbiter -> its filter's result.

    Returns
    -------
    pandas.DataFrame
        :data:`CORE_COLUMNS`, ``nees_dim`` (the state's dimension: NEES ~ chi2 of it),
        then ``<name>``, ``<name>_sigma`` and ``<name>_error`` of each parameter state
        (after the orbiter's six).
    """
    rows = []
    for res in results.values():
        names = list(res.names)
        for rec in res.records:
            row = {c: getattr(rec, c) for c in CORE_COLUMNS}
            row["nees_dim"] = len(names)
            for k, name in enumerate(names[6:], start=6):
                row[name] = rec.x[k]
                row[f"{name}_sigma"] = rec.sigma[k]
                row[f"{name}_error"] = rec.parameter_errors[name]
            rows.append(row)
    df = pd.DataFrame(rows)
    if df.empty:
        return pd.DataFrame(columns=[*CORE_COLUMNS, "nees_dim"])
    return df.sort_values(["t_s", "orbiter"], kind="stable").reset_index(drop=True)


def navigation_summary(results: dict) -> pd.DataFrame:
    """navigation_summary.csv: per orbiter and state, final and RMS error against sigma.

    Parameters
    ----------
    results : dict of str to NavigationResult
        Orbiter -> its filter's result.

    Returns
    -------
    pandas.DataFrame
        orbiter, state, unit, final_error, final_sigma, rms_error, crlb_sigma (of the
        data and the a priori at t0: the bound of a constant parameter; NaN for the
        position and velocity, which move), within_3_sigma (fraction of updates),
        n_updates, n_edited, status (the filter's: ok, doubtful, ...); one row per
        parameter state, then "position" and "velocity" (norms of the orbiter's errors
        and sqrt of their covariance's trace).
    """
    rows = []
    for orbiter, res in results.items():
        if not res.records:
            continue
        sig = np.array([r.sigma for r in res.records])
        obs = res.observability
        bound = np.asarray(obs.bound_sigma) if obs is not None else None
        n_edit = sum(r.edited for r in res.records)
        for k, name in enumerate(res.names[6:], start=6):
            err = np.array([r.parameter_errors[name] for r in res.records])
            rows.append({
                "orbiter": orbiter, "state": name, "unit": res.units[k],
                "final_error": err[-1], "final_sigma": sig[-1, k],
                "rms_error": float(np.sqrt(np.mean(err**2))),
                "crlb_sigma": float(bound[k]) if bound is not None else np.nan,
                "within_3_sigma": float(np.mean(np.abs(err) <= 3 * sig[:, k])),
                "n_updates": len(res.records), "n_edited": n_edit, "status": res.status,
            })  # fmt: skip
        for what, unit, suffix in (("position", "m", "m"), ("velocity", "m/s", "m_s")):
            e = np.array([getattr(r, f"{what}_error_{suffix}") for r in res.records])
            s = np.array([getattr(r, f"{what}_sigma_{suffix}") for r in res.records])
            rows.append({
                "orbiter": orbiter, "state": what, "unit": unit, "final_error": e[-1],
                "final_sigma": s[-1], "rms_error": float(np.sqrt(np.mean(e**2))),
                "crlb_sigma": np.nan, "within_3_sigma": float(np.mean(e <= 3 * s)),
                "n_updates": len(res.records), "n_edited": n_edit, "status": res.status,
            })  # fmt: skip
    return pd.DataFrame(rows)


def filter_vs_fixes(nav: pd.DataFrame, fixes: pd.DataFrame | None) -> pd.DataFrame:
    """Per orbiter: the filter's RMS position error beside the snapshot fixes' of the run.

    Parameters
    ----------
    nav : pandas.DataFrame
        navigation.csv.
    fixes : pandas.DataFrame or None
        fixes.csv (orbiter fixes: target = the orbiter; only status "ok" counted).

    Returns
    -------
    pandas.DataFrame
        orbiter, filter_rms_position_error_m (every update), filter_settled_from_s and
        filter_rms_settled_m (from the first update whose position sigma is below a
        tenth of the first update's: the estimate is then the ranges', not the a
        priori's, as a fix that passed its checks is), filter_updates,
        fixes_rms_error_m, fixes_ok, fixes_flagged.
    """
    rows = []
    for orbiter, g in nav.groupby("orbiter", sort=False):
        sig = g.position_sigma_m.to_numpy()
        settled = np.flatnonzero(sig <= SETTLED_SIGMA_FRACTION * sig[0])
        k = int(settled[0]) if len(settled) else len(g)
        tail = g.position_error_m.to_numpy()[k:]
        row = {"orbiter": orbiter,
               "filter_rms_position_error_m": float(np.sqrt(np.mean(g.position_error_m**2))),
               "filter_settled_from_s": float(g.t_s.iloc[k]) if k < len(g) else np.nan,
               "filter_rms_settled_m": float(np.sqrt(np.mean(tail**2))) if len(tail) else np.nan,
               "filter_updates": len(g), "fixes_rms_error_m": np.nan, "fixes_ok": 0,
               "fixes_flagged": 0}  # fmt: skip
        if fixes is not None and not fixes.empty and "target" in fixes:
            f = fixes[fixes.target == orbiter]
            ok = f[f.status == "ok"] if "status" in f else f
            row["fixes_ok"], row["fixes_flagged"] = len(ok), len(f) - len(ok)
            if len(ok):
                row["fixes_rms_error_m"] = float(np.sqrt(np.mean(ok.error_m**2)))
        rows.append(row)
    return pd.DataFrame(rows)


def plot_navigation(nav: pd.DataFrame):
    """Position error of each orbiter's filter with its 3-sigma envelope, over time.

    Parameters
    ----------
    nav : pandas.DataFrame
        navigation.csv.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per orbiter (log scale).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    orbiters = list(dict.fromkeys(nav.orbiter))
    fig, axes = plt.subplots(len(orbiters), 1, figsize=(8, 2.6 * len(orbiters)), squeeze=False)
    for ax, orbiter in zip(axes[:, 0], orbiters, strict=True):
        g = nav[nav.orbiter == orbiter]
        h = g.t_s / 3600.0
        ax.semilogy(h, g.position_error_m, lw=0.8, label="position error")
        ax.semilogy(h, 3 * g.position_sigma_m, lw=0.8, ls="--", label="3 sigma")
        ax.set_ylabel(f"{orbiter} [m]")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time [h]")
    fig.tight_layout()
    return fig


def plot_nees_band(ens: pd.DataFrame):
    """The ensemble's mean NEES per update with its chi-square band (a sweep's Monte Carlo).

    Parameters
    ----------
    ens : pandas.DataFrame
        navigation_ensemble.csv (:func:`relaysim.batch.nav_ensemble.navigation_ensemble`).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per (group, orbiter), log scale.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(dict.fromkeys(zip(ens.group, ens.orbiter, strict=True)))
    fig, axes = plt.subplots(len(keys), 1, figsize=(8, 2.8 * len(keys)), squeeze=False)
    for ax, (group, orbiter) in zip(axes[:, 0], keys, strict=True):
        g = ens[(ens.group == group) & (ens.orbiter == orbiter)]
        h = g.t_s / 3600.0
        ax.fill_between(h, g.band_lower, g.band_upper, color="0.85", label="95 % band")
        ax.semilogy(h, g.nees_mean, lw=0.8, label=f"mean NEES of {int(g.n_members.max())}")
        ax.axhline(float(g.nees_dim.iloc[0]), color="k", lw=0.6, ls=":")
        ax.set_ylabel("NEES")
        ax.set_title(f"{orbiter} {group}".strip(), fontsize=9)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time [h]")
    fig.tight_layout()
    return fig


__all__ = ["CORE_COLUMNS", "SETTLED_SIGMA_FRACTION", "filter_vs_fixes", "navigation_frame",
           "navigation_summary", "plot_navigation", "plot_nees_band"]  # fmt: skip
