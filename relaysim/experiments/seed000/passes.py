"""The pass of seed 000's ranging experiments: the orbit, the four probes and the fix epochs.

Seed 003's Eros scenario (``scenarios/eros.toml``: its body, gravity model and orbiter's
initial state). Four probes: a triangle of radius ~``spread_m`` around a sub-orbiter
point on the broad (+-y) face of the body, plus one probe at its centre (the 3-probe
cases drop the centre one). The pass is the interval around that epoch in which all
four probes see the orbiter above the elevation mask (default 0 deg). The ranges are the
noise-free two-way light-time ranges (zero delay, midpoint tag); the experiments that
add noise and fix the orbiter or a probe are :mod:`relaysim.experiments.seed000.ranging`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from relaysim.physics.body import Ellipsoid
from relaysim.physics.lighttime import two_way_light_time
from relaysim.physics.propagate import osculating_period_s, propagate
from relaysim.physics.surface import site_from_latlon
from relaysim.physics.trajectory import Trajectory
from relaysim.physics.visibility import elevation_many_rad

from ..bundled import bundled_scenario

PASS_SCENARIO = "eros"
"""The bundled scenario whose body, gravity and orbit the passes use."""


@dataclass(frozen=True)
class PassGeometry:
    """One pass over four probes (body frame).

    Parameters
    ----------
    body : Ellipsoid
        The body.
    traj : Trajectory
        The orbiter's trajectory (1.2 orbits).
    probes_m : numpy.ndarray
        (4, 3) probe positions [m], centre probe last.
    normals : numpy.ndarray
        (4, 3) the probes' unit surface normals.
    t_s : numpy.ndarray
        (N,) fix epochs [s]: the midpoint tags of the two-way exchanges.
    orbiter_m : numpy.ndarray
        (N, 3) the orbiter's true position at the fix epochs [m].
    ranges_m : numpy.ndarray
        (N, 4) noise-free two-way ranges [m], one column per probe.
    elevation_min_deg : numpy.ndarray
        (N,) lowest elevation of the orbiter seen from the four probes [deg].
    """

    body: Ellipsoid
    traj: Trajectory
    probes_m: np.ndarray
    normals: np.ndarray
    t_s: np.ndarray
    orbiter_m: np.ndarray
    ranges_m: np.ndarray
    elevation_min_deg: np.ndarray


def pass_geometry(
    n_epochs: int = 101,
    spread_m: float = 3000.0,
    mask_deg: float = 0.0,
    scenarios_dir: str | None = None,
    step_s: float = 5.0,
) -> PassGeometry:
    """Propagate 1.2 orbits; lay out the four probes and find the pass (see top).

    The centre probe is under the orbiter at the epoch in (P/4, P) whose sub-orbiter
    point is nearest the +-y side (|cos lon| smallest, |lat| < 30 deg): the broad face
    of the body, where a triangle of radius ``spread_m`` (along the surface, roughly) is
    nearly flat; on the tip of the long axis the normals would diverge.

    Parameters
    ----------
    n_epochs : int, default 101
        Fix epochs, evenly over the pass.
    spread_m : float, default 3000.0
        Radius of the probe triangle [m].
    mask_deg : float, default 0.0
        Elevation mask [deg]: the pass is where all four probes see the orbiter above it.
    scenarios_dir : str, optional
        Directory of the bundled scenarios (:data:`PASS_SCENARIO`).
    step_s : float, default 5.0
        Time step of the search for the pass and its edges [s].

    Returns
    -------
    PassGeometry
        The probes, the pass epochs and the noise-free ranges.

    Raises
    ------
    RuntimeError
        If the four probes do not all see the orbiter at the chosen epoch.
    """
    sc = bundled_scenario(PASS_SCENARIO, scenarios_dir)
    body, y0 = sc.body, sc.orbiters[0].state0_array
    period = osculating_period_s(y0, body)
    traj = propagate("orbiter", body, sc.gravity_field(), y0, 1.2 * period)
    t = np.arange(0.0, period, step_s)
    r = traj.position(t)
    lat = np.arctan2(r[:, 2], np.hypot(r[:, 0], r[:, 1]))
    lon = np.arctan2(r[:, 1], r[:, 0])
    score = np.abs(np.cos(lon)) + np.where(np.abs(lat) < math.radians(30.0), 0.0, 10.0)
    score += np.where(t > 0.25 * period, 0.0, 10.0)  # a whole pass, not one cut at t = 0
    i0 = int(np.argmin(score))
    lat0, lon0 = float(lat[i0]), float(lon[i0])
    centre = site_from_latlon(body, "p4", lat0, lon0)
    d = spread_m / float(np.linalg.norm(centre.r_m))
    latlon = [
        (lat0 + d * math.cos(th), lon0 + d * math.sin(th) / math.cos(lat0))
        for th in np.radians([90.0, 210.0, 330.0])
    ] + [(lat0, lon0)]
    sites = [site_from_latlon(body, f"p{k + 1}", la, lo) for k, (la, lo) in enumerate(latlon)]
    probes = np.array([s.r_m for s in sites])
    normals = np.array([s.normal for s in sites])
    t_all = np.arange(0.0, traj.t_end_s - 1.0, step_s)
    el = elevation_many_rad(probes, normals, traj.position(t_all)).min(axis=0)
    j0 = int(np.searchsorted(t_all, t[i0]))
    vis = el > math.radians(mask_deg)
    if not vis[j0]:
        raise RuntimeError("the probes do not all see the orbiter at its lowest point")
    lo = j0
    while lo > 0 and vis[lo - 1]:
        lo -= 1
    hi = j0
    while hi < vis.size - 1 and vis[hi + 1]:
        hi += 1
    t_fix = np.linspace(t_all[lo], t_all[hi], n_epochs)
    lt = [two_way_light_time(traj, probes[k], t_fix) for k in range(4)]
    ranges = np.stack([x.two_way_range_m for x in lt], axis=-1)
    t_tag = lt[3].t_tag_s
    el_fix = elevation_many_rad(probes, normals, traj.position(t_tag)).min(axis=0)
    return PassGeometry(
        body, traj, probes, normals, t_tag, traj.position(t_tag), ranges, np.degrees(el_fix)
    )


__all__ = [
    "PassGeometry",
    "pass_geometry",
]
