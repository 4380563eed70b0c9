"""visibility.csv, contacts.csv and sites.csv from window results."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

VISIBILITY_COLUMNS = [
    "orbiter",
    "probe",
    "lat_deg",
    "lon_deg",
    "visible_fraction",
    "n_windows",
    "mean_window_s",
    "max_window_s",
    "max_gap_s",
    "mean_range_visible_m",
    "min_range_visible_m",
    "max_range_visible_m",
    "mean_altitude_visible_m",
    "min_altitude_visible_m",
    "max_altitude_visible_m",
    "mean_radius_visible_m",
]


def visibility_frame(rows: list[tuple[str, object, object]]) -> pd.DataFrame:
    """Rows of (orbiter, Site, WindowStats) -> the visibility.csv table.

    Parameters
    ----------
    rows : list of tuple[str, Site, WindowStats]
        One per (orbiter, probe) with a trajectory of positive duration.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`VISIBILITY_COLUMNS` (SI units as their names say, angles [deg]).
    """
    out = []
    for orbiter, site, stats in rows:
        d = {
            "orbiter": orbiter,
            "probe": site.name,
            "lat_deg": math.degrees(site.lat_rad),
            "lon_deg": math.degrees(site.lon_rad),
        }
        d.update(dataclasses.asdict(stats))
        out.append(d)
    return pd.DataFrame(out).reindex(columns=VISIBILITY_COLUMNS)


def contacts_frame(windows: dict[tuple[str, str], np.ndarray]) -> pd.DataFrame:
    """Every window as a row (orbiter, probe, start_s, end_s, duration_s), by start time.

    Parameters
    ----------
    windows : dict of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> windows (K, 2) [start_s, end_s].

    Returns
    -------
    pandas.DataFrame
        Sorted by start_s, orbiter, probe; times [s]; no rows without windows.
    """
    cols = ["orbiter", "probe", "start_s", "end_s", "duration_s"]
    keys = [k for k, w in windows.items() if len(w)]
    if not keys:
        return pd.DataFrame(columns=cols)
    w = np.concatenate([np.asarray(windows[k], dtype=float).reshape(-1, 2) for k in keys])
    n = [len(windows[k]) for k in keys]
    df = pd.DataFrame(
        {
            "orbiter": np.repeat(np.array([o for o, _ in keys], dtype=object), n),
            "probe": np.repeat(np.array([p for _, p in keys], dtype=object), n),
            "start_s": w[:, 0],
            "end_s": w[:, 1],
            "duration_s": w[:, 1] - w[:, 0],
        }
    )
    return df.sort_values(["start_s", "orbiter", "probe"]).reset_index(drop=True)


LOS_LIST_MAX = 20
"""sites.csv names at most this many of the probes a probe sees directly (then "+N more")."""


def sites_frame(sites: list, pairs: np.ndarray | None = None) -> pd.DataFrame:
    """One row per probe: lat/lon [deg], body-frame position [m], outward normal, and
    the probes it sees directly (line of sight over the body).

    Time linear in the sites and pairs.

    Parameters
    ----------
    sites : list of Site
        The probes.
    pairs : numpy.ndarray, optional
        (K, 2) site indices (i, j) with a clear line of sight
        (:func:`relaysim.physics.visibility.visible_site_pairs`); None or empty: none.

    Returns
    -------
    pandas.DataFrame
        Columns probe, lat_deg, lon_deg, x_m, y_m, z_m, nx, ny, nz, n_visible_sites (the
        pairs per probe) and direct_line_of_sight_to (their names, "-" for none, the
        first :data:`LOS_LIST_MAX` and "+N more" beyond).
    """
    r = np.array([s.r_m for s in sites], dtype=float).reshape(-1, 3)
    n = np.array([s.normal for s in sites], dtype=float).reshape(-1, 3)
    names = [s.name for s in sites]
    pr = np.empty((0, 2)) if pairs is None else np.asarray(pairs).reshape(-1, 2)
    both = np.concatenate([pr, pr[:, ::-1]]).astype(np.int64)  # each pair from both ends
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    counts = np.bincount(both[:, 0], minlength=len(sites))
    ends = np.cumsum(counts)
    seen = ["-"] * len(sites)
    for i in np.flatnonzero(counts):
        group = both[ends[i] - counts[i] : ends[i], 1]
        text = " ".join(names[k] for k in group[:LOS_LIST_MAX])
        extra = len(group) - LOS_LIST_MAX
        seen[i] = text + (f" +{extra} more" if extra > 0 else "")
    return pd.DataFrame(
        {
            "probe": names,
            "lat_deg": np.degrees([s.lat_rad for s in sites]),
            "lon_deg": np.degrees([s.lon_rad for s in sites]),
            "x_m": r[:, 0],
            "y_m": r[:, 1],
            "z_m": r[:, 2],
            "nx": n[:, 0],
            "ny": n[:, 1],
            "nz": n[:, 2],
            "n_visible_sites": counts,
            "direct_line_of_sight_to": seen,
        }
    )


__all__ = [
    "visibility_frame",
    "contacts_frame",
    "sites_frame",
    "VISIBILITY_COLUMNS",
    "LOS_LIST_MAX",
]
