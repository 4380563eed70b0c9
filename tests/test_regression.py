"""The fixed-site regression table against an independent brute-force elevation sampler
(recomputed at a shorter duration; not compared with the committed file)."""

import math
from pathlib import Path

import numpy as np

from relaysim.experiments.seed003.regression import (
    REGRESSION_LATS_DEG,
    REGRESSION_LONS_DEG,
    regression_rows,
)
from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import propagate
from relaysim.scenario.load import load_scenario_path

ROOT = Path(__file__).resolve().parents[1]


def _site(abc_m, lat_deg, lon_deg):
    """Planetocentric (lat, lon) on the ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 and its
    outward normal, written out here (not relaysim.physics.surface)."""
    a, b, c = abc_m
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    u = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    r = u / math.sqrt((u[0] / a) ** 2 + (u[1] / b) ** 2 + (u[2] / c) ** 2)
    n = r / np.array([a, b, c]) ** 2
    return r, n / np.linalg.norm(n)


def test_fixed_site_visibility_matches_a_brute_force_sampler():
    path = str(ROOT / "scenarios" / "gaspra.toml")
    n_orbits = 10.0
    rows = regression_rows(path, n_orbits=n_orbits)
    assert [(r["lat_deg"], r["lon_deg"]) for r in rows] == [
        (la, lo) for la in REGRESSION_LATS_DEG for lo in REGRESSION_LONS_DEG
    ]
    sc = load_scenario_path(path)
    body = sc.body
    duration = rows[0]["duration_s"]
    assert duration == n_orbits * sc.period_s
    grav = gravity_model("c20c22", body)
    traj = propagate("relay", body, grav, sc.orbiters[0].state0_array, duration)
    n = 400_000
    dt = duration / n
    t = (np.arange(n) + 0.5) * dt  # midpoints: each sample stands for dt of time
    r_o = traj.position(t)
    for row in rows:
        r_s, nrm = _site((body.a_m, body.b_m, body.c_m), row["lat_deg"], row["lon_deg"])
        d = r_o - r_s
        sin_el = d @ nrm / np.linalg.norm(d, axis=1)
        frac = float(np.mean(sin_el > math.sin(sc.elevation_mask_rad)))
        # sampling error: each window edge misplaced by at most dt/2
        tol = row["n_windows"] * dt / duration + 1e-9
        assert abs(frac - row["visible_fraction"]) <= tol, row["site"]
        assert row["orbit_status"] == "ok" and row["gravity"] == "c20c22"
