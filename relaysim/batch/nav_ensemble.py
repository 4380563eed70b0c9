"""A sweep's Monte Carlo of the navigation filter: the ensemble's NEES per update.

``relaysim sweep --samples N`` on a scenario with ``[navigation]`` runs the scenario N
times with seeds base, base + 1, ...: each seed draws new range noise and a new
a-priori error of the filter (the navigation seed is the scenario's). Each point keeps
its navigation series (:func:`relaysim.runner.headline.sweep_point`), and
:func:`navigation_ensemble` reduces the ok points of each group of equal overrides to,
per orbiter and update k, the members' mean NEES against the two-sided chi-square band
of the mean of N values of dimension n (:func:`relaysim.estimation.consistency.chi2_band`)
- the consistency test of a filter (Bar-Shalom, Li & Kirubarajan 2001, sec. 5.4).

Members are aligned by update index. The ranging epochs do not depend on the seed when
the geometry does not, so the k-th update is at the same epoch in every member; where
they differ by more than :data:`EPOCH_TOLERANCE_S` the ensemble stops at that update and
says so, rather than average different epochs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..estimation.consistency import chi2_band

EPOCH_TOLERANCE_S = 1.0
"""Largest spread of the members' k-th epoch for the k-th update to be averaged [s]."""

ENSEMBLE_COLUMNS = ("group", "orbiter", "k", "t_s", "t_spread_s", "n_members", "nees_dim",
                    "nees_mean", "band_lower", "band_upper", "in_band")  # fmt: skip
"""The columns of navigation_ensemble.csv."""


def navigation_ensemble(
    sweep: pd.DataFrame, series_dir: str | Path, group_columns: list[str]
) -> tuple[pd.DataFrame, list[str]]:
    """The per-update ensemble NEES of each group of a sweep's ok points.

    Parameters
    ----------
    sweep : pandas.DataFrame
        The sweep CSV (columns status, seed, ``navigation_series`` and the varied keys).
    series_dir : str or Path
        Where the points wrote their series.
    group_columns : list of str
        The varied keys: points with equal values form one ensemble.

    Returns
    -------
    table : pandas.DataFrame
        :data:`ENSEMBLE_COLUMNS`, one row per (group, orbiter, update).
    notes : list of str
        Per ensemble: members, the fraction of updates in, above and below the band; and
        what was left out (failed points, series missing, epochs that differ).
    """
    rows, notes = [], []
    if "navigation_series" not in sweep:
        return pd.DataFrame(columns=list(ENSEMBLE_COLUMNS)), ["no navigation series"]
    ok = sweep[(sweep.status == "ok") & sweep.navigation_series.fillna("").astype(bool)]
    left = len(sweep) - len(ok)
    if left:
        notes.append(f"{left} point(s) failed or had no navigation series: left out")
    keyed = ok.groupby(group_columns, sort=False, dropna=False) if group_columns else [((), ok)]
    for key, g in keyed:
        label = _label(group_columns, key)
        series = [pd.read_csv(Path(series_dir) / name) for name in g.navigation_series]
        for orbiter in dict.fromkeys(series[0].orbiter):
            per = [s[s.orbiter == orbiter].reset_index(drop=True) for s in series]
            table, note = _one(per, label, orbiter)
            rows.append(table)
            notes.append(note)
    if not rows:
        return pd.DataFrame(columns=list(ENSEMBLE_COLUMNS)), notes or ["no ok point"]
    return pd.concat(rows, ignore_index=True)[list(ENSEMBLE_COLUMNS)], notes


def _label(columns, key) -> str:
    if not columns:
        return ""
    key = key if isinstance(key, tuple) else (key,)
    return " ".join(f"{c}={v}" for c, v in zip(columns, key, strict=True))


def _one(per: list[pd.DataFrame], group: str, orbiter: str) -> tuple[pd.DataFrame, str]:
    """The ensemble of one orbiter's members (aligned by update index)."""
    n_upd = min(len(s) for s in per)
    t = np.array([s.t_s.to_numpy()[:n_upd] for s in per])
    spread = t.max(axis=0) - t.min(axis=0)
    bad = np.flatnonzero(spread > EPOCH_TOLERANCE_S)
    cut = int(bad[0]) if len(bad) else n_upd
    nees = np.array([s.nees.to_numpy()[:cut] for s in per])
    dim = int(per[0].nees_dim.iloc[0])
    n = len(per)
    lo, hi = chi2_band(dim, n)
    mean = nees.mean(axis=0)
    inside = (mean >= lo) & (mean <= hi)
    table = pd.DataFrame({
        "group": group, "orbiter": orbiter, "k": np.arange(cut), "t_s": t[:, :cut].mean(axis=0),
        "t_spread_s": spread[:cut], "n_members": n, "nees_dim": dim, "nees_mean": mean,
        "band_lower": lo, "band_upper": hi, "in_band": inside,
    })  # fmt: skip
    where = f"{orbiter}{' ' + group if group else ''}"
    note = (
        f"navigation ensemble {where}: {n} members, {cut} updates; mean NEES (dimension "
        f"{dim}) in its 95 % band [{lo:.3g}, {hi:.3g}] at {100 * inside.mean():.0f} % of "
        f"updates, above at {100 * (mean > hi).mean():.0f} %, below at "
        f"{100 * (mean < lo).mean():.0f} %"
    )
    if cut < n_upd:
        note += f"; stopped at update {cut}: the members' epochs differ there"
    if len({len(s) for s in per}) > 1:
        note += f"; members have {min(len(s) for s in per)}-{max(len(s) for s in per)} updates"
    return table, note


__all__ = ["ENSEMBLE_COLUMNS", "EPOCH_TOLERANCE_S", "navigation_ensemble"]
