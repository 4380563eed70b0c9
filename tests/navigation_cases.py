"""The navigation filter's Gaspra case, shared by the navigation tests.

ranging-orbiter.toml's four probes (a triangle with one at the centre, on the -y face)
at seed 003's Gaspra (c20c22 field) under its relay orbit, ranged round-robin every 60 s
for a day (620 ranges in six passes with gaps of 1.5-2.3 h), sigma 0.316 m. The filters
consume a run's ``result.ranging.ranges`` offline (:func:`make_filter`).
"""

import types

import numpy as np

from relaysim.estimation.navigation import NavigationFilter, effective_range_sigma_m
from relaysim.estimation.navigation_config import NavigationConfig
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

GASPRA_RANGING = """
name = "ranging-gaspra"
description = "ranging-orbiter.toml's probes at Gaspra, one day, round-robin."
seed = 7
duration_days = 1

[body]
catalogue = "gaspra"

[[orbiters]]
name = "relay"
state_normalized = [0.0, 1.25, 0.0, 2.95, 0.0, 1.65]   # gaspra.toml's relay orbit

[[probes]]
name = "p1"
lat_deg = -4.03
lon_deg = -65.38

[[probes]]
name = "p2"
lat_deg = -25.30
lon_deg = -102.31

[[probes]]
name = "p3"
lat_deg = 17.24
lon_deg = -102.31

[[probes]]
name = "p4"
lat_deg = -4.03
lon_deg = -90.0

[ranging]
interval_s = 60.0
range_sigma_m = 0.316
schedule = "round-robin"
time_tag = "midpoint"

[relay]
matrix = false
"""


def run(sc):
    res = run_scenario(sc, plots=False)
    assert res.trajectories["relay"].status == "ok"
    return res


def ranges_of(res):
    return [r for r in res.ranging.ranges if r.orbiter == "relay"]


def make_filter(sc, res, t0_s=None, probes=None, delay_s=0.0, bias_m=0.0, **options):
    traj = res.trajectories["relay"]
    ranges = ranges_of(res)
    sites = {s.name: s.r_m for s in res.sites}
    cfg = NavigationConfig(**options)
    return NavigationFilter(
        cfg,
        sc.dynamics(cfg.frame),
        sc.body.omega_rad_s,
        "relay",
        lambda t: traj.state(np.array([t]))[0],
        sites if probes is None else {p: sites[p] for p in probes},
        effective_range_sigma_m(sc.ranging.range_sigma_m, sc.ranging.processing_jitter_s),
        true_delay_offset_s=delay_s,
        true_range_bias_m=bias_m,
        t0_s=ranges[0].t_tag_s - 60.0 if t0_s is None else t0_s,
    )


def column(out, name):
    return np.array([getattr(r, name) for r in out.records])


def probe_errors(rec):
    e = rec.parameter_errors
    return np.array(
        [np.linalg.norm([e[f"{p}_{a}"] for a in "xyz"]) for p in ("p1", "p2", "p3", "p4")]
    )


def scenario_at(tmp_dir, seed=7):
    """The case's scenario, written into tmp_dir and loaded, with its seed.

    Parameters
    ----------
    tmp_dir : pathlib.Path
        A directory for the TOML file.
    seed : int, default 7
        The scenario's seed (range noise; the navigation filter's a-priori draw).

    Returns
    -------
    Scenario
        The loaded scenario.
    """
    path = tmp_dir / f"ranging-gaspra-{seed}.toml"
    path.write_text(GASPRA_RANGING.replace("seed = 7", f"seed = {seed}"))
    return load_scenario_path(str(path))


def lite_run(sc):
    """A run of the case reduced to what the filters read (picklable, for a pool).

    Parameters
    ----------
    sc : Scenario
        The case's scenario.

    Returns
    -------
    types.SimpleNamespace
        trajectories (the relay's), sites, and ranging.ranges (the relay's).
    """
    res = run(sc)
    return types.SimpleNamespace(
        trajectories={"relay": res.trajectories["relay"]},
        sites=res.sites,
        ranging=types.SimpleNamespace(ranges=ranges_of(res)),
    )
