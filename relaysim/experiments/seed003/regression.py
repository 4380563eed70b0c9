"""Per-probe visibility at fixed sites: a regression table for the physics.

For each seed 003 scenario (body, orbit, elevation mask of its TOML file) six fixed
sites, latitudes ``REGRESSION_LATS_DEG`` x longitudes ``REGRESSION_LONS_DEG`` (body
frame, planetocentric, on the ellipsoid), the ``c20c22`` gravity model whatever the file says,
and ``n_orbits`` osculating periods. The table is committed in ``reports/paper/``
(``visibility_regression.csv``): the sites never move with the paper's placement rule
or a site fit, so a change in the propagator, the gravity field or the window finder
shows up as a diff of this file.
"""

from __future__ import annotations

import math
from concurrent.futures import Executor, Future

import numpy as np

from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import propagate
from relaysim.physics.surface import site_from_latlon
from relaysim.physics.windows import find_windows_many

from ...scenario.load import load_scenario_path

REGRESSION_LATS_DEG = (-45.0, 0.0, 45.0)
REGRESSION_LONS_DEG = (0.0, 90.0)
REGRESSION_GRAVITY = "c20c22"


def regression_sites(body) -> list:
    """The six fixed sites of ``body``.

    Parameters
    ----------
    body : Ellipsoid
        The body; the sites are on its surface.

    Returns
    -------
    list of Site
        Named ``lat<deg>_lon<deg>``, latitude-major (:data:`REGRESSION_LATS_DEG` x
        :data:`REGRESSION_LONS_DEG`).
    """
    return [
        site_from_latlon(body, f"lat{la:+.0f}_lon{lo:.0f}", math.radians(la), math.radians(lo))
        for la in REGRESSION_LATS_DEG
        for lo in REGRESSION_LONS_DEG
    ]


def regression_rows(path: str, n_orbits: float = 100.0) -> list[dict]:
    """Worker: one row per fixed site of the scenario at ``path`` (see the module docstring).

    Parameters
    ----------
    path : str
        A seed 003 scenario file (its first orbiter).
    n_orbits : float, default 100.0
        Duration in the scenario's periods (without one: its duration / 100).

    Returns
    -------
    list of dict
        Keys scenario, site, lat_deg, lon_deg, gravity, n_orbits, duration_s, orbit_status,
        visible_fraction, n_windows, mean_window_s, max_window_s (NaN without a window).
    """
    sc = load_scenario_path(path)
    body, orb = sc.body, sc.orbiters[0]
    period = sc.period_s or sc.duration_s / 100.0
    duration = n_orbits * period
    settings = sc.propagation.settings()
    grav = gravity_model(REGRESSION_GRAVITY, body)
    traj = propagate(orb.name, body, grav, orb.state0_array, duration, settings)
    sites = regression_sites(body)
    found = find_windows_many(traj, sites, sc.elevation_mask_rad)
    rows = []
    for s, w in zip(sites, found, strict=True):
        length = w[:, 1] - w[:, 0]
        rows.append(
            {
                "scenario": sc.name,
                "site": s.name,
                "lat_deg": math.degrees(s.lat_rad),
                "lon_deg": math.degrees(s.lon_rad),
                "gravity": REGRESSION_GRAVITY,
                "n_orbits": n_orbits,
                "duration_s": duration,
                "orbit_status": traj.status,
                "visible_fraction": float(np.sum(length)) / duration,
                "n_windows": len(w),
                "mean_window_s": float(np.mean(length)) if len(w) else float("nan"),
                "max_window_s": float(np.max(length)) if len(w) else float("nan"),
            }
        )
    return rows


def submit_regression(pool: Executor, paths: list[str], n_orbits: float = 100.0) -> list[Future]:
    """One :func:`regression_rows` job per scenario file on ``pool``.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        Where the jobs run.
    paths : list of str
        Scenario files.
    n_orbits : float, default 100.0
        As for :func:`regression_rows`.

    Returns
    -------
    list of concurrent.futures.Future
        One per path, in order.
    """
    return [pool.submit(regression_rows, p, n_orbits) for p in paths]


__all__ = [
    "REGRESSION_LATS_DEG",
    "REGRESSION_LONS_DEG",
    "regression_sites",
    "regression_rows",
    "submit_regression",
]
