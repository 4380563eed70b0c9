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
    """Rows of (orbiter, Site, WindowStats) -> the visibility.csv table."""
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
    """Every window as a row (orbiter, probe, start_s, end_s, duration_s), by start time."""
    parts = [
        pd.DataFrame({"orbiter": o, "probe": p, "start_s": w[:, 0], "end_s": w[:, 1]})
        for (o, p), w in windows.items()
        if len(w)
    ]
    if not parts:
        return pd.DataFrame(columns=["orbiter", "probe", "start_s", "end_s", "duration_s"])
    df = pd.concat(parts, ignore_index=True).sort_values(["start_s", "orbiter", "probe"])
    df["duration_s"] = df.end_s - df.start_s
    return df.reset_index(drop=True)


def sites_frame(sites: list, los: dict[tuple[str, str], bool] | None = None) -> pd.DataFrame:
    """One row per probe: lat/lon [deg], body-frame position [m], outward normal, and the
    probes it sees directly (line of sight over the body)."""
    rows = []
    for s in sites:
        seen = [b for (a, b), ok in (los or {}).items() if a == s.name and ok]
        rows.append(
            {
                "probe": s.name,
                "lat_deg": math.degrees(s.lat_rad),
                "lon_deg": math.degrees(s.lon_rad),
                "x_m": s.r_m[0],
                "y_m": s.r_m[1],
                "z_m": s.r_m[2],
                "nx": s.normal[0],
                "ny": s.normal[1],
                "nz": s.normal[2],
                "direct_line_of_sight_to": " ".join(seen) or "-",
            }
        )
    return pd.DataFrame(rows)


__all__ = ["visibility_frame", "contacts_frame", "sites_frame", "VISIBILITY_COLUMNS"]
